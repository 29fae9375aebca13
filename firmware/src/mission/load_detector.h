// load_detector.h — is the pallet on the hook? Pure (time injected), no heap.
//
// Supported mass from Newton's second law along z_W for the vehicle with what hangs on
// it: T_z = m (g + a_z), and with the IMU's specific force rotated into {W},
// f_Wz = g + a_z (the accelerometer measures exactly that, wind and gusts included), so
//     m = T_z / f_Wz                                   (no assumption a_z = 0)
// low-passed over tau. In a gust the vehicle accelerates vertically and T_z swings;
// dividing by the measured f_Wz takes that out, where T_z / g alone read a 3 m/s gust
// as a 30 % load change.
//
// The arm's joint torques (servo present current, xh430_chain) add the load's pull on
// the hook wherever the arm gives it a lever: tau_2 = F l_2 sin(theta_2) about joint 2
// for a vertical pull F at the hook (l_2 from joint 2 to the hook). In the hanging pose
// (theta_2 ~ 0) the lever vanishes and the torque carries no information about a
// vertical load: it is used only while |l_2 sin(theta_2)| > min_lever, as a second
// estimate averaged with the thrust's.
//
// Hysteresis: "loaded" once the mass over the empty-hook baseline exceeds on_frac of
// the pallet's mass for on_s; "empty" again once it falls under off_frac for off_s.
#pragma once

#include <cstdint>

namespace ah::mission {

struct LoadConfig {
    double tau = 0.3;          // low-pass of the supported mass [s]
    double on_frac = 0.5;      // of the pallet mass: loaded above this ...
    double off_frac = 0.25;    // ... empty again below this
    double on_s = 0.2, off_s = 0.3;
    double min_lever = 0.03;   // [m] joint-2 lever under which the torque says nothing
    double gravity = 9.80665;
};

struct LoadInput {
    double dt = 0.0;
    double thrust_z = 0.0;     // vertical share of the collective [N] (NaN: unknown)
    double f_wz = 0.0;         // vertical specific force in {W} [m/s^2] (NaN or <= 0: unknown, g used)
    double tau_j2 = 0.0;       // joint 2 torque from the servo current [N m] (NaN: none)
    double lever_j2 = 0.0;     // l_2 sin(theta_2) [m]
};

class LoadDetector {
public:
    void reset() { *this = LoadDetector(); }
    void update(const LoadConfig &c, const LoadInput &in);
    // the empty-hook baseline: the current estimate (thrust) and joint-2 torque
    void take_baseline();
    bool valid() const { return valid_; }
    bool has_baseline() const { return base_ok_; }
    double mass() const { return m_; }                        // supported mass, low-passed [kg]
    double load() const { return base_ok_ ? m_ - base_ + arm_load_ : 0.0; }  // over the baseline [kg]
    // hysteresis on load() against the pallet's mass
    bool loaded(const LoadConfig &c, double pallet_mass, double dt);
    bool is_loaded() const { return loaded_; }
    void force_loaded(bool v) { loaded_ = v; on_t_ = off_t_ = 0.0; }

private:
    bool valid_ = false, base_ok_ = false, loaded_ = false;
    double m_ = 0.0, base_ = 0.0;
    double tau_base_ = 0.0, tau_f_ = 0.0, arm_load_ = 0.0;
    double on_t_ = 0.0, off_t_ = 0.0;
};

}  // namespace ah::mission
