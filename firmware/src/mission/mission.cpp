// mission.cpp — see mission.h for the phases, aborts and the load inference.
#include "mission/mission.h"

#include <cmath>
#include "hal/flashmem.h"

namespace ah::mission {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kLandBelow = 0.3;   // land setpoint below the ground: the thrust goes to its minimum

bool finite3(const double v[3]) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

double wrap(double a)
{
    while (a > kPi) a -= 2.0 * kPi;
    while (a <= -kPi) a += 2.0 * kPi;
    return a;
}

double dist3(const double a[3], const double b[3])
{
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
}

bool estimate_ok(const Input &in)
{
    return in.est_ok && finite3(in.pos) && finite3(in.vel) && std::isfinite(in.joints[0]) &&
           std::isfinite(in.joints[1]);
}
}  // namespace

AH_FLASHMEM bool Mission::valid(const Description &d)
{
    const double scalars[] = {d.pallet_yaw, d.cruise_alt, d.carry_alt, d.speed_xy, d.speed_z, d.speed_hook,
                              d.hook_drop, d.hook_in_loop, d.pallet_mass, d.stow_angle, d.joint_rate};
    for (double s : scalars)
        if (!std::isfinite(s)) return false;
    if (!finite3(d.pallet) || !finite3(d.place)) return false;
    if (!(d.speed_xy > 0.0 && d.speed_z > 0.0 && d.speed_hook > 0.0 && d.joint_rate > 0.0)) return false;
    if (!(d.hook_drop > 0.0 && d.hook_in_loop > 0.0 && d.pallet_mass > 0.0)) return false;
    // transits must keep the hanging hook (and the pallet under it) above both ends
    const double low = d.pallet[2] > d.place[2] ? d.pallet[2] : d.place[2];
    const double pick_z = d.pallet[2] + d.hook_in_loop + d.hook_drop;
    const double place_z = d.place[2] + d.hook_in_loop + d.hook_drop;
    if (d.cruise_alt <= low + d.hook_in_loop + d.hook_drop || d.carry_alt <= pick_z || d.carry_alt <= place_z)
        return false;
    return std::fabs(d.stow_angle) < 0.5 * kPi;
}

AH_FLASHMEM StartResult Mission::start(const Description &d, const Input &in)
{
    if (out_.phase != Phase::Idle && out_.phase != Phase::Done) return StartResult::Busy;
    if (!valid(d)) return StartResult::BadDescription;
    if (!estimate_ok(in) || !in.link_ok) return StartResult::NotReady;
    d_ = d;
    for (int j = 0; j < 3; ++j) {
        home_[j] = in.pos[j];
        out_.pos[j] = in.pos[j];
        out_.vel[j] = 0.0;
    }
    ground_z_ = in.pos[2];
    pallet_xy_[0] = d.pallet[0];
    pallet_xy_[1] = d.pallet[1];
    abort_from_ = Phase::Idle;
    out_.yaw = wrap(d.pallet_yaw + 0.5 * kPi);
    out_.joints[0] = in.joints[0];
    out_.joints[1] = in.joints[1];
    out_.abort = Abort::None;
    out_.success = false;
    out_.loaded = false;
    out_.load_mass = 0.0;
    load_.reset();
    load_cfg_.tau = cfg_.load_tau;
    load_cfg_.on_frac = cfg_.load_fraction;
    load_cfg_.off_frac = 0.6 * cfg_.load_fraction;
    load_cfg_.gravity = cfg_.gravity;
    degraded_t_ = 0.0;
    seen_n_ = 0;
    retries_ = 0;
    link_lost_t_ = 0.0;
    abort_req_ = false;
    enter(Phase::Takeoff, in);
    return StartResult::Ok;
}

void Mission::abort_command() { abort_req_ = true; }

double Mission::elapsed(const Input &in) const
{
    return in.now_us > phase_t0_us_ ? 1e-6 * static_cast<double>(in.now_us - phase_t0_us_) : 0.0;
}

AH_FLASHMEM void Mission::set_speed_xy(double v, uint32_t now_us)
{
    if (!(v > 0.0 && v < 1e3)) return;
    d_.speed_xy = v;
    const bool xy_leg = out_.phase == Phase::FlyToPallet || out_.phase == Phase::Carry ||
                        (out_.phase == Phase::Return && sub_ == 1);
    if (!xy_leg) return;  // the legs still to come take it as they are entered
    leg_.speed = v;
    const double t = now_us > phase_t0_us_ ? 1e-6 * static_cast<double>(now_us - phase_t0_us_) : 0.0;
    const double need = t + dist3(leg_.goal, out_.pos) / v + cfg_.timeout_margin;
    if (need > timeout_) timeout_ = need;  // a slower leg gets the time it needs
}

void Mission::set_leg(const double goal[3], double speed)
{
    for (int j = 0; j < 3; ++j) leg_.goal[j] = goal[j];
    leg_.speed = speed;
    timeout_ = dist3(goal, out_.pos) / speed + cfg_.timeout_margin;
}

void Mission::enter(Phase p, const Input &in)
{
    out_.phase = p;
    phase_t0_us_ = in.now_us;
    dwell_t_ = 0.0;
    landed_t_ = 0.0;
    wait_t_ = 0.0;
    hook_off_valid_ = false;
    sub_ = 0;
    out_.armed = p != Phase::Idle && p != Phase::Done;
    double g[3] = {out_.pos[0], out_.pos[1], out_.pos[2]};
    switch (p) {
    case Phase::Takeoff:
        joint_goal_[0] = joint_goal_[1] = 0.0;
        g[2] = d_.cruise_alt;
        set_leg(g, d_.speed_z);
        break;
    case Phase::FlyToPallet:
        joint_goal_[0] = 0.0;
        joint_goal_[1] = d_.stow_angle;
        g[0] = d_.pallet[0];
        g[1] = d_.pallet[1];
        set_leg(g, d_.speed_xy);
        break;
    case Phase::Descend:
        g[2] = d_.pallet[2] + d_.hook_in_loop + d_.hook_drop;
        set_leg(g, d_.speed_z);
        break;
    case Phase::LowerHook:
    case Phase::Release:
        // Release keeps the hook in the loop until the base is down at its height (step)
        joint_goal_[0] = 0.0;
        joint_goal_[1] = p == Phase::LowerHook ? 0.0 : out_.joints[1];
        set_leg(g, 1.0);
        timeout_ = std::fabs(d_.stow_angle) / d_.joint_rate + cfg_.timeout_margin;
        break;
    case Phase::Lift:
        g[2] = d_.carry_alt;
        set_leg(g, d_.speed_hook);
        timeout_ += cfg_.catch_wait;
        break;
    case Phase::Carry:
        g[0] = d_.place[0];
        g[1] = d_.place[1];
        set_leg(g, d_.speed_xy);
        timeout_ += cfg_.carry_dwell;
        break;
    case Phase::Place:
        g[2] = d_.place[2] + d_.hook_in_loop + d_.hook_drop;
        set_leg(g, d_.speed_hook);
        break;
    case Phase::Return:
        g[2] = d_.cruise_alt > out_.pos[2] ? d_.cruise_alt : out_.pos[2];
        set_leg(g, d_.speed_z);
        break;
    case Phase::Land:
        g[2] = ground_z_ - kLandBelow;
        set_leg(g, cfg_.land_speed);
        break;
    case Phase::AbortLand:
        abort_step(kSetDown, in);
        break;
    case Phase::AbortHold:
        // freeze the arm where it is: a hook in the loop stays in the loop
        joint_goal_[0] = out_.joints[0];
        joint_goal_[1] = out_.joints[1];
        set_leg(g, 1.0);
        timeout_ = cfg_.hold_s;
        break;
    case Phase::Idle:
    case Phase::Done:
        set_leg(g, 1.0);
        break;
    }
}

bool Mission::move_setpoint(double dt)
{
    double d[3], n = 0.0;
    for (int j = 0; j < 3; ++j) {
        d[j] = leg_.goal[j] - out_.pos[j];
        n += d[j] * d[j];
    }
    n = std::sqrt(n);
    const double step = leg_.speed * dt;
    if (n <= step || n < 1e-9) {
        for (int j = 0; j < 3; ++j) {
            out_.pos[j] = leg_.goal[j];
            out_.vel[j] = 0.0;
        }
        return true;
    }
    for (int j = 0; j < 3; ++j) {
        out_.pos[j] += d[j] / n * step;
        out_.vel[j] = d[j] / n * leg_.speed;
    }
    return false;
}

bool Mission::slew_joints(double dt)
{
    bool done = true;
    const double step = d_.joint_rate * dt;
    for (int j = 0; j < 2; ++j) {
        const double e = joint_goal_[j] - out_.joints[j];
        if (std::fabs(e) <= step) {
            out_.joints[j] = joint_goal_[j];
        } else {
            out_.joints[j] += e > 0.0 ? step : -step;
            done = false;
        }
    }
    return done;
}

bool Mission::near(const Input &in, const double goal[3], double tol_p, double tol_v) const
{
    const double v = std::sqrt(in.vel[0] * in.vel[0] + in.vel[1] * in.vel[1] + in.vel[2] * in.vel[2]);
    return dist3(in.pos, goal) < tol_p && v < tol_v;
}

bool Mission::dwell(bool cond, double dt, double need)
{
    dwell_t_ = cond ? dwell_t_ + dt : 0.0;
    return dwell_t_ >= need;
}

void Mission::begin_abort(Abort why, const Input &in)
{
    abort_from_ = out_.phase;
    // the hook may be in the loop: loaded, lowered into it, rising in it before the catch
    // (still low), or setting it down; swinging it out elsewhere could hook the loop
    const double z_set = d_.pallet[2] + d_.hook_in_loop + d_.hook_drop;
    abort_hook_in_loop_ = out_.loaded || abort_from_ == Phase::LowerHook || abort_from_ == Phase::Place ||
                          abort_from_ == Phase::Release || (abort_from_ == Phase::Lift && out_.pos[2] < z_set + 0.05);
    out_.abort = why;
    for (double &v : out_.vel) v = 0.0;
    enter(Phase::AbortHold, in);
}

void Mission::abort_step(int from, const Input &in)
{
    // after an estimator fault the app judges only the vertical channel (that is all the
    // set-down, unhook and climb need) and the sidestep is a short move relative to the
    // estimate where it stands: a drifting fix moves little in the seconds it takes, and
    // landing straight down over the pallet is what tips the vehicle over
    const bool trusted = estimate_ok(in);
    const double z_set = d_.pallet[2] + d_.hook_in_loop + d_.hook_drop;  // the pallet's ground, flat
    const bool hook_in_loop = abort_hook_in_loop_;
    if (out_.abort == Abort::EstimatorFault && trusted && from == kSetDown) {
        // the app has held the estimate, not this setpoint, since the fault: start from there
        out_.pos[0] = in.pos[0];
        out_.pos[1] = in.pos[1];
    }
    const double dx = out_.pos[0] - pallet_xy_[0], dy = out_.pos[1] - pallet_xy_[1];
    const bool over_pallet = std::sqrt(dx * dx + dy * dy) < cfg_.clear_radius;
    double g[3] = {out_.pos[0], out_.pos[1], out_.pos[2]};
    int s = trusted ? from : kDescend;
    if (s == kSetDown && !out_.loaded) s = kUnhook;  // only a load needs setting down
    if (s == kUnhook && !hook_in_loop) s = kClimb;
    if (s == kClimb && !over_pallet) s = kDescend;
    sub_ = s;
    phase_t0_us_ = in.now_us;
    dwell_t_ = 0.0;
    landed_t_ = 0.0;
    switch (s) {
    case kSetDown:
        g[2] = z_set;
        set_leg(g, d_.speed_hook);
        break;
    case kUnhook:
        joint_goal_[0] = 0.0;
        joint_goal_[1] = d_.stow_angle;
        set_leg(g, 1.0);
        timeout_ = std::fabs(d_.stow_angle) / d_.joint_rate + cfg_.timeout_margin;
        break;
    case kClimb:
        if (g[2] < z_set + cfg_.clear_climb) g[2] = z_set + cfg_.clear_climb;
        set_leg(g, d_.speed_z);
        break;
    case kSidestep: {
        // to clear_radius from the pallet on the -x_B side (the vehicle heads out_.yaw)
        const double ux = -std::cos(out_.yaw), uy = -std::sin(out_.yaw);
        if (out_.abort == Abort::EstimatorFault) {  // relative: clear_radius beyond where we believe it is
            const double along = dx * ux + dy * uy;
            const double go = cfg_.clear_radius - along > 0.0 ? cfg_.clear_radius - along : 0.0;
            g[0] = out_.pos[0] + go * ux;
            g[1] = out_.pos[1] + go * uy;
        } else {
            g[0] = pallet_xy_[0] + cfg_.clear_radius * ux;
            g[1] = pallet_xy_[1] + cfg_.clear_radius * uy;
        }
        set_leg(g, d_.speed_hook);
        break;
    }
    default:
        g[2] = ground_z_ - kLandBelow;
        set_leg(g, cfg_.land_speed);
        break;
    }
}

const Output &Mission::step(const Input &in)
{
    double dt = 0.0;
    if (have_last_ && in.now_us > last_us_) dt = 1e-6 * static_cast<double>(in.now_us - last_us_);
    if (dt > 0.1) dt = 0.1;   // a stalled caller must not teleport the setpoint
    last_us_ = in.now_us;
    have_last_ = true;
    const bool est = estimate_ok(in);
    const Phase p = out_.phase;

    if (p == Phase::Idle || p == Phase::Done) {
        abort_req_ = false;
        out_.armed = false;
        if (est)
            for (int j = 0; j < 3; ++j) {
                out_.pos[j] = in.pos[j];
                out_.vel[j] = 0.0;
            }
        return out_;
    }
    update_load(in, dt);
    if (out_.loaded && est) {  // it hangs under the hook
        pallet_xy_[0] = in.pos[0];
        pallet_xy_[1] = in.pos[1];
    }

    // degraded but flyable: hold the setpoint where it is, advance nothing, let no
    // timeout run; an estimate that stays degraded too long aborts (with a usable one)
    const bool degraded = est && in.degraded && p != Phase::Land && p != Phase::AbortHold && p != Phase::AbortLand;
    degraded_t_ = degraded ? degraded_t_ + dt : 0.0;
    if (degraded) {
        const uint64_t pause = static_cast<uint64_t>(dt * 1e6);
        phase_t0_us_ = phase_t0_us_ + pause < in.now_us ? phase_t0_us_ + pause : in.now_us;
    }

    if (p != Phase::AbortHold && p != Phase::AbortLand) {
        link_lost_t_ = in.link_ok ? 0.0 : link_lost_t_ + dt;
        if (abort_req_) {
            begin_abort(Abort::Command, in);
        } else if (!est || degraded_t_ > cfg_.degraded_max_s) {
            begin_abort(Abort::EstimatorFault, in);
        } else if (link_lost_t_ > cfg_.link_timeout && p != Phase::Land) {
            begin_abort(Abort::LinkLoss, in);
        } else if (elapsed(in) > timeout_) {
            begin_abort(p == Phase::Lift ? Abort::NotCaught : p == Phase::Place ? Abort::NotPlaced : Abort::Timeout,
                        in);
        }
        abort_req_ = false;
    }

    if (degraded && degraded_t_ <= cfg_.degraded_max_s) {
        for (double &v : out_.vel) v = 0.0;
        dwell_t_ = 0.0;
        return out_;
    }
    const bool at_goal = move_setpoint(dt);
    const bool joints_at = slew_joints(dt);
    const bool joints_settled = joints_at && std::fabs(in.joints[0] - joint_goal_[0]) < cfg_.joint_tol &&
                                std::fabs(in.joints[1] - joint_goal_[1]) < cfg_.joint_tol;
    const bool arrived = at_goal && est && near(in, leg_.goal, cfg_.tol_pos, cfg_.tol_vel);
    // fine: the position error and velocity low-passed over fine_tau inside the fine
    // tolerance (gusts and turbulence shake the instantaneous values by centimetres while
    // the mean sits on the goal; in still air the two agree)
    const double a_f = dt > 0.0 ? dt / (cfg_.fine_tau + dt) : 0.0;
    double e2 = 0.0, v2 = 0.0;
    for (int j = 0; j < 3; ++j) {
        fine_e_[j] += a_f * (in.pos[j] - leg_.goal[j] - fine_e_[j]);
        fine_v_[j] += a_f * (in.vel[j] - fine_v_[j]);
        e2 += fine_e_[j] * fine_e_[j];
        v2 += fine_v_[j] * fine_v_[j];
    }
    const bool fine = at_goal && est && near(in, leg_.goal, cfg_.fine_gate * cfg_.fine_pos, cfg_.fine_gate * cfg_.fine_vel) &&
                      e2 < cfg_.fine_pos * cfg_.fine_pos && v2 < cfg_.fine_vel * cfg_.fine_vel;

    switch (out_.phase) {
    case Phase::Takeoff:
        if (arrived) enter(Phase::FlyToPallet, in);
        break;
    case Phase::FlyToPallet:
        if (arrived) enter(Phase::Descend, in);
        break;
    case Phase::Descend:
        if (dwell(fine, dt, cfg_.fine_dwell)) enter(Phase::LowerHook, in);
        break;
    case Phase::LowerHook:
        if (joints_settled) track_hook(in, dt, sub_ == 1);
        if (sub_ == 0) {
            if (dwell(joints_settled && fine, dt, cfg_.hook_dwell)) sub_ = 1;
        } else if (hook_over_handle(in) || (wait_t_ += dt) > cfg_.lift_gate_max_s) {
            load_.take_baseline();   // the empty-hook baseline of the supported mass
            enter(Phase::Lift, in);
        }
        break;
    case Phase::Lift:
        if (sub_ == 0) {
            if (arrived && out_.loaded) {
                enter(Phase::Carry, in);
            } else if (dwell(arrived, dt, cfg_.catch_wait)) {
                if (retries_ >= cfg_.catch_retries) {
                    begin_abort(Abort::NotCaught, in);
                } else {
                    // missed: the hook hangs 0.6 m above the loop; stow it there, then the approach again
                    ++retries_;
                    joint_goal_[1] = d_.stow_angle;
                    timeout_ = std::fabs(d_.stow_angle) / d_.joint_rate + cfg_.timeout_margin;
                    phase_t0_us_ = in.now_us;
                    dwell_t_ = 0.0;
                    sub_ = 1;
                }
            }
        } else if (out_.loaded) {  // a late catch after all: keep the hook where it holds it
            joint_goal_[1] = out_.joints[1];
            sub_ = 0;
            dwell_t_ = 0.0;
        } else if (dwell(joints_settled, dt, cfg_.hook_dwell)) {
            enter(Phase::FlyToPallet, in);
        }
        break;
    case Phase::Carry:
        if (dwell(arrived, dt, cfg_.carry_dwell)) enter(Phase::Place, in);
        break;
    case Phase::Place:
        if (placed(in, at_goal, dt)) {
            pallet_xy_[0] = d_.place[0];  // set down where it was to go
            pallet_xy_[1] = d_.place[1];
            enter(Phase::Release, in);
        }
        break;
    case Phase::Release:
        if (sub_ == 0) {
            const bool low = at_goal && est && std::fabs(in.pos[2] - leg_.goal[2]) < cfg_.release_z_tol &&
                             std::fabs(in.vel[2]) < cfg_.fine_vel;
            if (dwell(low, dt, cfg_.release_dwell) || (wait_t_ += dt) > cfg_.release_wait_max_s) {
                joint_goal_[1] = d_.stow_angle;
                dwell_t_ = 0.0;
                sub_ = 1;
            }
        } else if (dwell(joints_settled, dt, cfg_.hook_dwell)) {
            enter(Phase::Return, in);
        }
        break;
    case Phase::Return:
        if (sub_ == 0 && arrived) {
            double g[3] = {home_[0], home_[1], leg_.goal[2]};
            set_leg(g, d_.speed_xy);
            phase_t0_us_ = in.now_us;
            sub_ = 1;
        } else if (sub_ == 1 && arrived) {
            joint_goal_[0] = joint_goal_[1] = 0.0;   // hang the arm as it stood at take-off
            timeout_ = std::fabs(d_.stow_angle) / d_.joint_rate + cfg_.timeout_margin;
            phase_t0_us_ = in.now_us;
            dwell_t_ = 0.0;
            sub_ = 2;
        } else if (sub_ == 2 && dwell(joints_settled, dt, cfg_.hook_dwell)) {
            enter(Phase::Land, in);
        }
        break;
    case Phase::AbortLand:
        if (sub_ != kDescend) {
            const bool late = elapsed(in) > timeout_;   // a step that cannot finish gives way
            if (!est)
                abort_step(kDescend, in);
            else if (sub_ == kSetDown && (placed(in, at_goal, dt) || late))
                abort_step(kUnhook, in);
            else if (sub_ == kUnhook && (dwell(joints_settled, dt, cfg_.hook_dwell) || late))
                abort_step(kClimb, in);
            else if (sub_ == kClimb && (arrived || late))
                abort_step(kSidestep, in);
            else if (sub_ == kSidestep && (arrived || late))
                abort_step(kDescend, in);
            break;
        }
        [[fallthrough]];
    case Phase::Land: {
        if (landed(in, est, dt)) {
            out_.success = out_.phase == Phase::Land;
            for (double &v : out_.vel) v = 0.0;
            enter(Phase::Done, in);
        }
        break;
    }
    case Phase::AbortHold:
        for (double &v : out_.vel) v = 0.0;
        if (elapsed(in) >= cfg_.hold_s) enter(Phase::AbortLand, in);
        break;
    case Phase::Idle:
    case Phase::Done:
        break;
    }
    return out_;
}

AH_FLASHMEM const char *phase_name(Phase p)
{
    switch (p) {
    case Phase::Idle: return "idle";
    case Phase::Takeoff: return "takeoff";
    case Phase::FlyToPallet: return "fly_to_pallet";
    case Phase::Descend: return "descend";
    case Phase::LowerHook: return "lower_hook";
    case Phase::Lift: return "lift";
    case Phase::Carry: return "carry";
    case Phase::Place: return "place";
    case Phase::Release: return "release";
    case Phase::Return: return "return";
    case Phase::Land: return "land";
    case Phase::Done: return "done";
    case Phase::AbortHold: return "abort_hold";
    case Phase::AbortLand: return "abort_land";
    }
    return "?";
}

AH_FLASHMEM const char *abort_name(Abort a)
{
    switch (a) {
    case Abort::None: return "none";
    case Abort::Command: return "command";
    case Abort::EstimatorFault: return "estimator_fault";
    case Abort::LinkLoss: return "link_loss";
    case Abort::Timeout: return "timeout";
    case Abort::NotCaught: return "not_caught";
    case Abort::NotPlaced: return "not_placed";
    }
    return "?";
}

}  // namespace ah::mission
