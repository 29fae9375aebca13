// frames.cpp — the frame changes as quaternion products with shared_c:
//   q_NED_FRD = q_NED_ENU (x) q_ENU_FLU (x) q_FLU_FRD
// q_NED_ENU is 180 deg about (x + y)/sqrt(2) (its own inverse), q_FLU_FRD 180 deg about x.
#include "mavlink/frames.h"

#include <cmath>

#include "aerohook/ah_rotation.h"

namespace ah::mav {
namespace {
constexpr double kS = 0.70710678118654752440;  // 1/sqrt(2)
const double kQ_NED_ENU[4] = {0.0, kS, kS, 0.0};
const double kQ_FLU_FRD[4] = {0.0, 1.0, 0.0, 0.0};
}  // namespace

void enu_to_ned(const double enu[3], float ned[3])
{
    ned[0] = static_cast<float>(enu[1]);
    ned[1] = static_cast<float>(enu[0]);
    ned[2] = static_cast<float>(-enu[2]);
}

void ned_to_enu(const float ned[3], double enu[3])
{
    enu[0] = ned[1];
    enu[1] = ned[0];
    enu[2] = -static_cast<double>(ned[2]);
}

void flu_to_frd(const double flu[3], float frd[3])
{
    frd[0] = static_cast<float>(flu[0]);
    frd[1] = static_cast<float>(-flu[1]);
    frd[2] = static_cast<float>(-flu[2]);
}

void frd_to_flu(const float frd[3], double flu[3])
{
    flu[0] = frd[0];
    flu[1] = -static_cast<double>(frd[1]);
    flu[2] = -static_cast<double>(frd[2]);
}

void quat_enu_flu_to_ned_frd(const double q_enu_flu[4], float q_ned_frd[4])
{
    double tmp[4], out[4];
    ah_quat_mul(kQ_NED_ENU, q_enu_flu, tmp);
    ah_quat_mul(tmp, kQ_FLU_FRD, out);
    if (out[0] < 0) {  // same rotation; a non-negative w reads better on a ground station
        for (double &v : out) v = -v;
    }
    for (int k = 0; k < 4; ++k) q_ned_frd[k] = static_cast<float>(out[k]);
}

void euler_ned_frd_to_quat_enu_flu(double roll, double pitch, double yaw, double q_enu_flu[4])
{
    // q_NED_FRD = Rz(yaw) Ry(pitch) Rx(roll) as a quaternion product
    const double qz[4] = {std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
    const double qy[4] = {std::cos(pitch / 2), 0, std::sin(pitch / 2), 0};
    const double qx[4] = {std::cos(roll / 2), std::sin(roll / 2), 0, 0};
    double qzy[4], q_ned_frd[4], tmp[4];
    ah_quat_mul(qz, qy, qzy);
    ah_quat_mul(qzy, qx, q_ned_frd);
    // q_ENU_FLU = q_ENU_NED (x) q_NED_FRD (x) q_FRD_FLU; both fixed rotations are self-inverse
    ah_quat_mul(kQ_NED_ENU, q_ned_frd, tmp);
    ah_quat_mul(tmp, kQ_FLU_FRD, q_enu_flu);
    if (q_enu_flu[0] < 0) {
        for (int k = 0; k < 4; ++k) q_enu_flu[k] = -q_enu_flu[k];
    }
}

double yaw_ned_to_enu(double yaw_ned)
{
    return 1.5707963267948966 - yaw_ned;
}

}  // namespace ah::mav
