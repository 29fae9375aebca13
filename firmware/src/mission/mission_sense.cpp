// mission_sense.cpp — what the mission concludes from its sensors: the load on the
// hook (load_detector.h), "placed" (hook geometry and load drop together), "landed"
// (the estimator-independent land detector where the app has one) and the pallet the
// camera sees (re-planning the approach onto it). See mission.h.
#include <cmath>

#include "mission/mission.h"
#include "hal/flashmem.h"

namespace ah::mission {
namespace {
constexpr double kPi = 3.14159265358979323846;

double wrap_pi(double a)
{
    while (a > kPi) a -= 2.0 * kPi;
    while (a <= -kPi) a += 2.0 * kPi;
    return a;
}
}  // namespace

void Mission::update_load(const Input &in, double dt)
{
    LoadInput li;
    li.dt = dt;
    li.thrust_z = in.thrust_z;
    // measured vertical specific force if the app has it, else g + the acceleration estimate
    li.f_wz = std::isfinite(in.f_wz) ? in.f_wz : cfg_.gravity + (std::isfinite(in.accel_z) ? in.accel_z : 0.0);
    li.tau_j2 = in.tau_j2;
    li.lever_j2 = in.lever_j2;
    load_.update(load_cfg_, li);
    const bool have_base = out_.phase >= Phase::Lift && out_.phase <= Phase::Return;
    out_.load_mass = have_base ? load_.load() : 0.0;
    if (in.load_flag >= 0) {
        out_.loaded = in.load_flag == 1;
        load_.force_loaded(out_.loaded);
    } else if (have_base || out_.phase == Phase::AbortHold || out_.phase == Phase::AbortLand) {
        out_.loaded = load_.loaded(load_cfg_, d_.pallet_mass, dt);
    } else {
        load_.force_loaded(false);
        out_.loaded = false;
    }
}

// Placed: the hook geometry says the pallet's bottom is down on the place surface
// (base height - hook_drop - hook_in_loop within place_z_tol of it, with the setpoint
// at its goal) and the load has dropped with it (the hysteresis says empty), for
// place_dwell. No fine horizontal hold
// is asked for: the pallet is down where it is, wind or not.
bool Mission::placed(const Input &in, bool at_goal, double dt)
{
    const double surface = (out_.phase == Phase::Place ? d_.place[2] : d_.pallet[2]);
    const double bottom = in.pos[2] - d_.hook_drop - d_.hook_in_loop;
    const bool down = at_goal && std::fabs(bottom - surface) < cfg_.place_z_tol && std::fabs(in.vel[2]) < cfg_.tol_vel;
    return dwell(down && !out_.loaded, dt, cfg_.place_dwell);
}

// Landed: with the app's estimator-independent land detector (thrust low, no vertical
// acceleration, still: safety/land_detector.h) nothing is called landed without it, so
// a failed estimate never ends the flight in the air. The estimate, where trusted,
// must agree (still, at home height or blocked by something under the vehicle).
bool Mission::landed(const Input &in, bool est, double dt)
{
    bool est_says = false;
    if (est) {
        const bool still = std::fabs(in.vel[2]) < cfg_.landed_vz;
        const bool down = in.pos[2] < ground_z_ + 0.05;
        const bool blocked = out_.pos[2] < in.pos[2] - 0.15;   // something under us higher than home
        est_says = still && (down || blocked);
    }
    bool cond;
    if (in.ground_contact >= 0)
        cond = in.ground_contact == 1 && (est_says || !est);
    else
        cond = est_says;
    landed_t_ = cond ? landed_t_ + dt : 0.0;
    if (in.ground_contact < 0 && !est) return elapsed(in) > timeout_;  // blind, no detector: its time
    return landed_t_ >= cfg_.landed_time;
}

// The hook's mean offset from the base (the tilt that holds the base against a steady
// wind carries it downwind by hook_drop sin(tilt)), low-passed over hook_tau while it
// hangs; with steer the base's goal moves so that this mean hook sits over the handle.
void Mission::track_hook(const Input &in, double dt, bool steer)
{
    if (!(std::isfinite(in.hook[0]) && std::isfinite(in.hook[1]))) return;
    const double off[2] = {in.hook[0] - in.pos[0], in.hook[1] - in.pos[1]};
    const double a = dt > 0.0 ? dt / (cfg_.hook_tau + dt) : 0.0;
    for (int j = 0; j < 2; ++j) hook_off_[j] = hook_off_valid_ ? hook_off_[j] + a * (off[j] - hook_off_[j]) : off[j];
    hook_off_valid_ = true;
    if (!steer) return;
    leg_.goal[0] = d_.pallet[0] - hook_off_[0];
    leg_.goal[1] = d_.pallet[1] - hook_off_[1];
}

// The hook inside the loop's capture now and lift_lead from now (at its present
// velocity), across the loop's plane (y_P) and along it (x_P). Without a hook estimate
// the base's fine hold is all there is to go on: true.
bool Mission::hook_over_handle(const Input &in) const
{
    for (int j = 0; j < 2; ++j)
        if (!std::isfinite(in.hook[j]) || !std::isfinite(in.hook_vel[j])) return true;
    const double c = std::cos(d_.pallet_yaw), s = std::sin(d_.pallet_yaw);
    for (int k = 0; k < 2; ++k) {
        const double lead = k == 0 ? 0.0 : cfg_.lift_lead;
        const double ex = in.hook[0] + lead * in.hook_vel[0] - d_.pallet[0];
        const double ey = in.hook[1] + lead * in.hook_vel[1] - d_.pallet[1];
        if (std::fabs(c * ex + s * ey) > cfg_.lift_gate_along || std::fabs(-s * ex + c * ey) > cfg_.lift_gate_across)
            return false;
    }
    return true;
}

AH_FLASHMEM bool Mission::observe_pallet(const double pos[3], double yaw, const Input &in)
{
    const Phase p = out_.phase;
    if (p != Phase::Takeoff && p != Phase::FlyToPallet && p != Phase::Descend) return false;
    if (!(std::isfinite(pos[0]) && std::isfinite(pos[1]) && std::isfinite(yaw))) return false;
    // running mean over the last seen_frames frames (a first-order filter with that memory)
    double dyaw = wrap_pi(yaw - d_.pallet_yaw);
    if (dyaw > 0.5 * kPi) dyaw -= kPi;   // the loop spans x_P: turned by pi is the same pallet
    if (dyaw < -0.5 * kPi) dyaw += kPi;
    const double obs[3] = {pos[0], pos[1], dyaw};
    if (seen_n_ < cfg_.seen_frames) ++seen_n_;
    for (int k = 0; k < 3; ++k) seen_sum_[k] = seen_n_ == 1 ? obs[k] : seen_sum_[k] + (obs[k] - seen_sum_[k]) / seen_n_;
    if (seen_n_ < 3) return false;  // one frame is no pallet
    const double mx = seen_sum_[0], my = seen_sum_[1];
    const double ex = mx - d_.pallet[0], ey = my - d_.pallet[1];
    const double shift = std::sqrt(ex * ex + ey * ey);
    d_.pallet[0] = mx;
    d_.pallet[1] = my;
    pallet_xy_[0] = mx;
    pallet_xy_[1] = my;
    if (p != Phase::Descend && std::fabs(seen_sum_[2]) > cfg_.seen_yaw_min) {  // turn only while level
        d_.pallet_yaw = wrap_pi(d_.pallet_yaw + seen_sum_[2]);
        out_.yaw = wrap_pi(d_.pallet_yaw + 0.5 * kPi);
        seen_sum_[2] = 0.0;
    }
    if (p == Phase::FlyToPallet) {
        leg_.goal[0] = mx;
        leg_.goal[1] = my;
    } else if (p == Phase::Descend) {
        const double hx = in.pos[0] - mx, hy = in.pos[1] - my;
        if (std::sqrt(hx * hx + hy * hy) > cfg_.tol_pos) {
            enter(Phase::FlyToPallet, in);  // level first: never come down diagonally onto it
        } else {
            leg_.goal[0] = mx;
            leg_.goal[1] = my;
            if (shift > cfg_.fine_pos) dwell_t_ = 0.0;
        }
    }
    return shift > 1e-4;
}

}  // namespace ah::mission
