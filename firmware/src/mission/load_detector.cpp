// load_detector.cpp — see load_detector.h.
#include "mission/load_detector.h"

#include <cmath>

namespace ah::mission {

void LoadDetector::update(const LoadConfig &c, const LoadInput &in)
{
    double f = in.f_wz;
    // a specific force far from g is a jolt (touchdown, the hook catching): not a weighing
    if (!std::isfinite(f) || f < 0.5 * c.gravity || f > 1.5 * c.gravity) f = c.gravity;
    const double a = in.dt > 0.0 ? in.dt / (c.tau + in.dt) : 0.0;
    if (std::isfinite(in.thrust_z)) {
        const double m = in.thrust_z / f;  // T_z = m f_Wz
        if (!valid_) {
            m_ = m;
            valid_ = true;
        } else {
            m_ += a * (m - m_);
        }
    }
    // joint 2: the load's pull over the lever the arm gives it (tau_2 = F l_2 sin theta_2)
    arm_load_ = 0.0;
    if (std::isfinite(in.tau_j2)) {
        tau_f_ += a * (in.tau_j2 - tau_f_);
        if (base_ok_ && std::fabs(in.lever_j2) > c.min_lever) {
            const double m_arm = (tau_f_ - tau_base_) / (in.lever_j2 * c.gravity);
            // averaged with the thrust's estimate: the correction is half the difference
            arm_load_ = 0.5 * (m_arm - (m_ - base_));
        }
    }
}

void LoadDetector::take_baseline()
{
    base_ = m_;
    tau_base_ = tau_f_;
    base_ok_ = valid_;
}

bool LoadDetector::loaded(const LoadConfig &c, double pallet_mass, double dt)
{
    if (!base_ok_) {
        loaded_ = false;
        return false;
    }
    const double l = load();
    if (!loaded_) {
        on_t_ = l > c.on_frac * pallet_mass ? on_t_ + dt : 0.0;
        if (on_t_ >= c.on_s) {
            loaded_ = true;
            off_t_ = 0.0;
        }
    } else {
        off_t_ = l < c.off_frac * pallet_mass ? off_t_ + dt : 0.0;
        if (off_t_ >= c.off_s) {
            loaded_ = false;
            on_t_ = 0.0;
        }
    }
    return loaded_;
}

}  // namespace ah::mission
