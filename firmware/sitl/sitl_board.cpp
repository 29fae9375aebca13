// sitl_board.cpp — the SITL binary's board: FlightApp on the host simulation HAL with
// the chip models, fed by the bench or by HIL frames (sitl_board.h).
#include "sitl_board.h"

#include <cmath>
#include <cstring>

#include "app/vehicle_default.h"
#include "capi/app_api.h"
#include "capi/sensors_api.h"
#include "chips/sim_fast_baro.h"
#include "chips/sim_fast_chips.h"
#include "chips/sim_fast_xh430.h"
#include "aerohook/ah_rng.h"

namespace ah::sitl {
namespace {

// the I2C address plan of the board (docs/sensors.md), all on Wire
constexpr uint8_t kLsm = 0x6A, kMpu = 0x68, kLis = 0x1C, kHmc = 0x1E, kBmp388 = 0x76, kBmp180 = 0x77;
constexpr uint32_t kI2cHz = 1000000;      // Wire at Fast-mode Plus
constexpr uint8_t kServoBaudCode = 6;     // XH430 Baud Rate register: 4 Mbps, the firmware's bus rate
constexpr int32_t kServoZeroCounts = 2048;  // XH430 Present Position at the horn's centre
constexpr uint32_t kPassFirstUs = 100;    // the pass runs at the start of the period
// the Earth field in {W} (ENU) [T]: horizontal towards north, dipping down; the
// estimator's reference field has the same direction (ah_est_default_params)
constexpr double kMagW[3] = {0.0, 0.2e-4, -0.43e-4};
constexpr double kP0Pa = 101325.0;        // ISA sea-level pressure
constexpr double kGaussToTesla = 1e-4;
constexpr double kHpaToPa = 100.0;
// XH430 Current Limit register 648 x 2.69 mA (XH430 e-Manual, control table)
constexpr double kServoCurrentFullA = 648 * 2.69e-3;
constexpr double kPi = 3.14159265358979323846;
// the bench IMU's white noise per sample (the lockstep SITL's defaults): a live MEMS
// sensor flips LSBs every sample, and the firmware counts a bit-identical one as stuck
constexpr double kAccelSigma = 0.03;   // [m/s^2]
constexpr double kGyroSigma = 0.002;   // [rad/s]
constexpr uint64_t kBenchSeed = 1;

struct Board {
    double servo_time_s = 0.0;  // the servos' own clock (their Realtime Tick)
    mavlink_status_t camera_tx{};
    ah_rng_t rng{};
    double gravity = 9.81;      // the vehicle's |g| (params.toml)
};
Board g_board;  // one board per process

bool finite3(float a, float b, float c) { return std::isfinite(a) && std::isfinite(b) && std::isfinite(c); }

}  // namespace

bool board_boot(const hostlib::BoardPorts &ports, double battery_v)
{
    ah_fast_chips_enable(kLsm, kMpu);
    ah_fast_mags_enable(kLis, kHmc);
    ah_fast_baros_enable(kBmp388, kBmp180);
    ah_vehicle_t v;
    ah_vehicle_default(&v);
    const uint8_t ids[2] = {1, 2};
    const int32_t zero[2] = {kServoZeroCounts, kServoZeroCounts};
    const double km[2] = {v.servo_km, v.servo_km}, iota[2] = {v.servo_iota, v.servo_iota};
    bool ok = ah_fast_dxl_reset(2, ids, zero, km, iota, 12.0, 30.0) == 0;
    for (int k = 0; k < 2; ++k) ok &= ah_fast_dxl_poke(k, 8, &kServoBaudCode, 1) == 0;
    for (uint8_t port = 0; port < 3; ++port) ah_sim_i2c_set_clock(port, kI2cHz);
    g_board = Board{};
    g_board.gravity = v.gravity;
    ah_rng_seed(&g_board.rng, kBenchSeed);
    bench_sensors();
    hostlib::set_board_ports(&ports);
    ah_sim_set_time_us(0);
    ok &= ah_app_create(0, 0) == 1;
    ah_app_set_battery(battery_v);
    return ok;
}

void bench_sensors()
{
    double n[6];
    for (double &x : n) x = ah_rng_normal(&g_board.rng);
    // specific force at rest: +g up (FLU), no rotation
    ah_fast_imu_set_truth(kAccelSigma * n[0], kAccelSigma * n[1], g_board.gravity + kAccelSigma * n[2], kGyroSigma * n[3],
                          kGyroSigma * n[4], kGyroSigma * n[5]);
    ah_fast_mags_set_field(kMagW[0], kMagW[1], kMagW[2]);      // level, body axes = world axes
    ah_fast_baros_set_truth(kP0Pa, 25.0);
}

void bench_camera(CompanionLink &link)
{
    // level and still at the origin, body x east: NED (0, 0, 0), roll 0, pitch 0, yaw +90 deg
    float cov[21] = {};
    cov[0] = NAN;  // covariance unknown
    mavlink_message_t m;
    mavlink_msg_vision_position_estimate_pack_status(1, MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY, &g_board.camera_tx, &m,
                                                     ah_sim_time_us(), 0.0f, 0.0f, 0.0f, 0.0f, 0.0f,
                                                     static_cast<float>(kPi / 2), cov, 0);
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    const uint16_t n = mavlink_msg_to_send_buffer(buf, &m);
    link.feed(buf, n);
    uint8_t sink[8192];
    link.take(sink, sizeof sink);  // what the firmware tells the camera: nobody listens on the bench
}

bool hil_sensors(const mavlink_hil_sensor_t &h)
{
    if (!finite3(h.xacc, h.yacc, h.zacc) || !finite3(h.xgyro, h.ygyro, h.zgyro) ||
        !finite3(h.xmag, h.ymag, h.zmag) || !std::isfinite(h.abs_pressure) || !std::isfinite(h.temperature))
        return false;
    // FRD -> FLU: x kept, y and z negated
    ah_fast_imu_set_truth(h.xacc, -h.yacc, -h.zacc, h.xgyro, -h.ygyro, -h.zgyro);
    ah_fast_mags_set_field(h.xmag * kGaussToTesla, -h.ymag * kGaussToTesla, -h.zmag * kGaussToTesla);
    ah_fast_baros_set_truth(h.abs_pressure * kHpaToPa, h.temperature);
    return true;
}

void board_step(uint32_t dt_us, const double theta[2], const double theta_dot[2])
{
    const uint32_t t0 = ah_sim_time_us();
    ah_app_advance(kPassFirstUs < dt_us ? kPassFirstUs : dt_us);
    ah_fast_dxl_exchange2(theta[0], theta[1], theta_dot[0], theta_dot[1], g_board.servo_time_s);
    const uint32_t spent = ah_sim_time_us() - t0;
    if (spent < dt_us) ah_app_advance(dt_us - spent);
    g_board.servo_time_s += dt_us * 1e-6;
}

void board_controls(float controls[16])
{
    std::memset(controls, 0, 16 * sizeof controls[0]);
    const app::FlightApp *app = hostlib::board_app();
    if (app == nullptr) return;
    const ah_vehicle_t &v = app->vehicle();
    const double span = v.esc_pulse_max_us - v.esc_pulse_min_us;
    for (int i = 0; i < 4; ++i) {
        const double u = (ah_app_pwm_pulse_us(i) - v.esc_pulse_min_us) / span;
        controls[i] = static_cast<float>(u < 0.0 ? 0.0 : u > 1.0 ? 1.0 : u);
    }
    for (int j = 0; j < 2; ++j) {
        const double c = ah_fast_dxl_current(j) / kServoCurrentFullA;
        controls[4 + j] = static_cast<float>(c < -1.0 ? -1.0 : c > 1.0 ? 1.0 : c);
    }
}

}  // namespace ah::sitl
