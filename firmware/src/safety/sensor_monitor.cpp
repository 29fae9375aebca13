// sensor_monitor.cpp — see sensor_monitor.h.
#include "safety/sensor_monitor.h"

#include <cmath>

namespace ah::safety {

double tilt_rad(const double q[4])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double n2 = w * w + x * x + y * y + z * z;
    if (!(n2 > 0.0)) return NAN;
    double r22 = (w * w - x * x - y * y + z * z) / n2;
    r22 = r22 > 1.0 ? 1.0 : (r22 < -1.0 ? -1.0 : r22);
    return std::acos(r22);
}

void SensorMonitor::reset(uint32_t now_us)
{
    st_ = MonitorState{};
    imu_last_us_ = now_us;
    have_sample_ = same_ = servo_seen_ = rate_over_ = tilt_over_ = false;
    servo_ok_us_ = now_us;
}

void SensorMonitor::imu(const MonitorConfig &c, uint32_t now_us, bool fresh, const double gyro[3], const double accel[3])
{
    if (fresh) {
        const double v[6] = {gyro[0], gyro[1], gyro[2], accel[0], accel[1], accel[2]};
        bool identical = have_sample_;
        for (int k = 0; k < 6; ++k) {
            identical = identical && v[k] == last_[k];
            last_[k] = v[k];
        }
        if (identical && !same_) {
            same_ = true;
            same_since_us_ = imu_last_us_;  // the first of the identical run
        } else if (!identical) {
            same_ = false;
        }
        have_sample_ = true;
        imu_last_us_ = now_us;
        double rate2 = 0.0;
        for (int k = 0; k < 3; ++k) rate2 += gyro[k] * gyro[k];
        rate_over_ = !identical && !(std::sqrt(rate2) <= c.rate_max);  // NaN too
    }
    st_.attitude_limit = rate_over_ || tilt_over_;
    st_.imu_lost = now_us - imu_last_us_ >= c.imu_timeout_us;
    st_.imu_stuck = same_ && now_us - same_since_us_ >= c.stuck_us;
}

void SensorMonitor::attitude(const MonitorConfig &c, const double q[4], bool flying)
{
    tilt_over_ = flying && !(tilt_rad(q) <= c.tilt_max);
    st_.attitude_limit = rate_over_ || tilt_over_;
}

void SensorMonitor::servos(const MonitorConfig &c, uint32_t now_us, bool running, bool answered)
{
    if (!running) {  // bring-up or stopped: nothing to lose yet
        servo_ok_us_ = now_us;
        return;
    }
    if (answered) {
        servo_ok_us_ = now_us;
        servo_seen_ = true;
    }
    st_.servo_lost = servo_seen_ && now_us - servo_ok_us_ >= c.servo_timeout_us;
}

}  // namespace ah::safety
