// lockstep_pallet.cpp — the companion's pallet camera inside a compiled span (see
// lockstep_pallet.h): the same geometry, noise and packing as the Python model
// (aerohook.sim.perturb.PalletCamera and aerohook.vision.pipeline.pallet_fields), operation
// for operation, so the frames are byte for byte the ones it would send.
#include "lockstep_pallet.h"

#include <cmath>
#include <cstring>

#include "aerohook/ah_rotation.h"

namespace ah::lockstep {

void world_to_body(const double q[4], const double v[3], double out[3])
{
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    const double r00 = 1 - 2 * (y * y + z * z), r01 = 2 * (x * y - z * w), r02 = 2 * (x * z + y * w);
    const double r10 = 2 * (x * y + z * w), r11 = 1 - 2 * (x * x + z * z), r12 = 2 * (y * z - x * w);
    const double r20 = 2 * (x * z - y * w), r21 = 2 * (y * z + x * w), r22 = 1 - 2 * (x * x + y * y);
    out[0] = r00 * v[0] + r10 * v[1] + r20 * v[2];
    out[1] = r01 * v[0] + r11 * v[1] + r21 * v[2];
    out[2] = r02 * v[0] + r12 * v[1] + r22 * v[2];
}

mavlink_status_t sender(uint32_t seq)
{
    mavlink_status_t s;
    std::memset(&s, 0, sizeof s);
    s.current_tx_seq = static_cast<uint8_t>(seq);
    return s;
}

namespace {

// c = a b of row-major 3x3 matrices, each sum taken in index order
void mat3_mul(const double a[9], const double b[9], double c[9])
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double s = a[3 * i] * b[j];
            s = s + a[3 * i + 1] * b[3 + j];
            s = s + a[3 * i + 2] * b[6 + j];
            c[3 * i + j] = s;
        }
}

}  // namespace

bool pallet_visible(const ah_lockstep_config_t &c, const ah_world_truth_t &tr, double *range)
{
    const double *p = tr.pallet_pos_W, *xi = tr.xi;
    const double d_W[3] = {p[0] - xi[0], p[1] - xi[1], p[2] + c.pallet_marker_dz - xi[2]};
    double b[3];
    world_to_body(xi + 3, d_W, b);
    *range = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    if (b[2] >= -c.pallet_min_range) return false;
    return std::fabs(b[0] / -b[2]) < c.pallet_tan_half_x && std::fabs(b[1] / -b[2]) < c.pallet_tan_half_y;
}

// LANDING_TARGET (MAV_FRAME_LOCAL_NED, type LANDING_TARGET_TYPE_VISION_FIDUCIAL: the pallet's
// markers, as the vision companion and the Python model send it; position valid) of
// the pallet frame seen at t_us with noise n: the position noisy by sigma_per_m times the
// range (a third of it along z), the yaw by yaw_sigma; its pose ENU -> NED, the frame's
// quaternion FLU->ENU -> FRD->NED (R_NED = W R B, W swapping x and y and negating z, B = diag(1, -1, -1))
uint16_t pallet_frame(const ah_lockstep_config_t &c, const ah_world_truth_t &tr, double range, uint64_t t_us,
                      uint32_t seq, const double n[4], uint8_t *out)
{
    const double k = c.pallet_sigma_per_m, *pp = tr.pallet_pos_W;
    const double p[3] = {pp[0] + n[0] * k * range, pp[1] + n[1] * k * range, pp[2] + (0.3 * n[2]) * k * range};
    const double yaw = tr.pallet_yaw + c.pallet_yaw_sigma * n[3];
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    const double R[9] = {cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0};
    static const double W[9] = {0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0};
    static const double B[9] = {1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0};
    double q1[4], r[9], wr[9], m[9], q[4];
    ah_quat_from_mat(R, q1);
    ah_quat_to_mat(q1, r);
    mat3_mul(W, r, wr);
    mat3_mul(wr, B, m);
    ah_quat_from_mat(m, q);
    const float qf[4] = {float(q[0]), float(q[1]), float(q[2]), float(q[3])};
    mavlink_status_t s = sender(seq);
    mavlink_message_t msg;
    mavlink_msg_landing_target_pack_status(c.camera_sysid, c.camera_compid, &s, &msg, t_us, 0, MAV_FRAME_LOCAL_NED,
                                           0.0f, 0.0f, float(range), 0.0f, 0.0f, float(p[1]), float(p[0]),
                                           float(-p[2]), qf, LANDING_TARGET_TYPE_VISION_FIDUCIAL, 1);
    return mavlink_msg_to_send_buffer(out, &msg);
}

}  // namespace ah::lockstep

extern "C" {

uint32_t ah_lockstep_pallet_frame(const ah_lockstep_config_t *cfg, const void *truth, uint64_t t_us, uint32_t seq,
                                  const double noise[4], uint8_t *out, double *range_m)
{
    if (!cfg || !truth || !noise || !out || !range_m) return 0;
    const ah_world_truth_t &tr = *static_cast<const ah_world_truth_t *>(truth);
    *range_m = 0.0;
    if (tr.pallet_carried || !ah::lockstep::pallet_visible(*cfg, tr, range_m)) return 0;
    return ah::lockstep::pallet_frame(*cfg, tr, *range_m, t_us, seq, noise, out);
}

}  // extern "C"
