// sensor_monitor.h — the sensor-loss monitors of the failsafe machine, pure (time
// injected): every IMU lost (no sample for imu_timeout), a stuck IMU (bit-identical
// samples for stuck_window: a live MEMS sensor's noise flips LSBs every sample, so a
// frozen output register or a latched-up chip repeats itself — PX4's "sensor stale"
// check), the attitude limits (measured body rate over rate_max, estimated tilt over
// tilt_max: the vehicle is tumbling before the estimator's divergence test would see
// it) and the servos (no healthy reply for servo_timeout while the chain runs).
#pragma once

#include <cstdint>

namespace ah::safety {

struct MonitorConfig {
    uint32_t imu_timeout_us = 20000;
    uint32_t stuck_us = 50000;
    double rate_max = 5.236;     // [rad/s] (300 deg/s)
    double tilt_max = 1.047;     // [rad]
    uint32_t servo_timeout_us = 300000;
};

struct MonitorState {
    bool imu_lost = false;
    bool imu_stuck = false;
    bool attitude_limit = false;
    bool servo_lost = false;
};

class SensorMonitor {
public:
    void reset(uint32_t now_us);
    // Once per pass: fresh = a new IMU sample arrived (gyro [rad/s], accel [m/s^2], FLU).
    void imu(const MonitorConfig &c, uint32_t now_us, bool fresh, const double gyro[3], const double accel[3]);
    // The estimator's attitude (body FLU -> world ENU, [w x y z]); only while flying.
    void attitude(const MonitorConfig &c, const double q[4], bool flying);
    // running: the chain is in its running phase; answered: both servos replied healthy
    // in the latest cycle.
    void servos(const MonitorConfig &c, uint32_t now_us, bool running, bool answered);
    const MonitorState &state() const { return st_; }

private:
    MonitorState st_;
    uint32_t imu_last_us_ = 0;
    bool have_sample_ = false;
    double last_[6] = {};
    uint32_t same_since_us_ = 0;
    bool same_ = false;
    uint32_t servo_ok_us_ = 0;
    bool servo_seen_ = false;
    bool rate_over_ = false, tilt_over_ = false;  // the latest verdicts (the machine latches)
};

// Tilt of the body z axis from the world's up [rad] (acos of R[2][2], eq 3.6).
double tilt_rad(const double q[4]);

}  // namespace ah::safety
