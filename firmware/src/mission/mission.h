// mission.h — the pick-and-place mission as a pure state machine (PX4 navigator
// style): commands + estimated state + time in, setpoints out; no clock, no I/O,
// no heap. One Mission object per vehicle, stepped at the control rate.
//
// Phases (happy path):
//   Idle -> Takeoff (vertical to cruise_alt, arm hanging) -> FlyToPallet (level at
//   cruise_alt to above the hook point, arm stowed) -> Descend (until the hanging
//   hook would sit in the loop's opening) -> LowerHook (joint 2 swings the hook
//   down across the loop plane, through the opening; then it waits for the hook itself
//   to hang over the handle) -> Lift (climb: the hook meets the loop's bar; the load
//   appears; a miss stows the hook and goes round again, FlyToPallet) -> Carry (level at carry_alt to above the
//   place point) -> Place (descend until the pallet rests: the load disappears)
//   -> Release (once the hook is down in the opening, joint 2 swings it back out across
//   the loop plane) -> Return
//   (climb, fly home, hang the arm) -> Land (descend until ground contact) -> Done.
// The vehicle heads pallet_yaw + pi/2 throughout: joint 2 (about y_B, +theta_2
// moves the hook to -x_B, docs/conventions.md) then swings the hook perpendicular to
// the loop's plane (y_P = 0), which is how a hook enters and leaves a loop.
//
// In wind the base hovers on its fine tolerance while the hook, 0.3 m under it, is
// carried off by the tilt that holds the base against the wind and by the gusts'
// buffeting; the loop takes it only within +-2 cm across its plane. So with the hook's
// estimate (Input::hook, forward kinematics of the estimated state) the base is moved to
// put the mean hook over the handle, and the lift starts only when the hook is there now
// and will still be there lift_lead later (its velocity). A lift that ends at carry_alt
// without the load stows the hook clear above the loop and flies the approach again,
// catch_retries times, before the NotCaught abort.
//
// Aborts (command, estimator fault or invalid estimate, link lost longer than
// link_timeout, a phase timeout, the pallet not caught): AbortHold (keep the last
// setpoint for hold_s) -> AbortLand -> Done. A carried pallet is never let go in the
// air: the hook stays in the loop (joint targets frozen, never stowed while loaded).
// AbortLand never lands on the pallet (the landing gear would stand on it and tip):
//   SetDown  (loaded) descend to the height that puts the hook in the loop with the
//            pallet on the ground, until the load is gone;
//   Unhook   (the hook possibly in the loop: loaded, or aborted in LowerHook, Place,
//            Release, or low in Lift) joint 2 swings the hook out (as Release);
//   Climb, Sidestep (the vehicle within clear_radius of where the pallet is) up by
//            clear_climb, then level to clear_radius from the pallet on the hook's
//            side (-x_B: the stowed hook moves away from the loop, never across it);
//   Descend  at land_speed until ground contact.
// Each step that runs past its leg time + timeout_margin gives way to the next. After
// an estimator fault (or if the estimate fails during those steps) it descends where
// it is: no manoeuvre on an estimate it does not trust.
//
// Load: a hook-loaded flag from a sensor if the caller has one (load_flag 0/1),
// else inferred from the thrust: supported mass m = T_z / (g + a_z), low-passed;
// "loaded" when m exceeds the baseline measured with the hook empty (LowerHook) by
// load_fraction * pallet_mass. Relative, so unknown vehicle-mass errors cancel.
#pragma once

#include <cmath>

#include <cstdint>

#include "mission/load_detector.h"
#include "mission/mission_description.h"

namespace ah::mission {

enum class Phase : uint8_t {
    Idle, Takeoff, FlyToPallet, Descend, LowerHook, Lift, Carry, Place, Release, Return, Land, Done,
    AbortHold, AbortLand,
};

// The estimate as the mission sees it: Ok, Degraded (usable, but no phase advances on
// it: Input::degraded) or Lost (Input::est_ok false: abort, vertical legs only).
enum class Health : uint8_t { Ok, Degraded, Lost };

enum class Abort : uint8_t { None, Command, EstimatorFault, LinkLoss, Timeout, NotCaught, NotPlaced };

// What the operator uploads (the fields: mission_description.h), with the defaults.
struct Description : ah_mission_description_t {
    Description() : ah_mission_description_t()
    {
        pallet[0] = 1.0;
        place[1] = 1.0;
        cruise_alt = 1.0;
        carry_alt = 1.0;
        speed_xy = 0.5;
        speed_z = 0.3;
        speed_hook = 0.2;
        hook_drop = 0.305;
        hook_in_loop = 0.12;
        pallet_mass = 0.15;
        stow_angle = 1.0;
        joint_rate = 0.5;
    }
};

struct Config {
    double tol_pos = 0.10, tol_vel = 0.15;        // transit arrival [m], [m/s]
    double fine_pos = 0.012, fine_vel = 0.03;     // hover before lowering / setting down
    double fine_dwell = 1.0;                      // time inside the fine tolerance [s]
    double fine_tau = 0.4;                        // low-pass of the error the fine tolerance judges [s]
    double fine_gate = 3.0;                       // the instantaneous error within this many tolerances too
    double carry_dwell = 2.0;                     // settle the swinging pallet above the place point [s]
    double hook_dwell = 1.0;                      // arm settled after a swing [s]
    double joint_tol = 0.05;                      // [rad]
    double timeout_margin = 15.0;                 // phase timeout = leg time + margin [s]
    double catch_wait = 2.0;                      // at carry_alt without a load -> NotCaught [s]
    double hold_s = 3.0;                          // AbortHold duration [s]
    double land_speed = 0.3;                      // [m/s]
    double link_timeout = 2.0;                    // link lost longer than this -> abort [s]
    double load_tau = 0.3;                        // low-pass of the supported mass [s]
    double load_fraction = 0.5;                   // of pallet_mass
    double landed_vz = 0.05, landed_time = 0.5;   // ground contact [m/s], [s]
    double gravity = 9.80665;
    // abort landing beside the pallet: the landing gear's half-span (0.12 m) + the
    // pallet's half-diagonal (0.125 m) + margin; and the climb that lifts the feet and
    // the stowed hook over the pallet and its loop before the sidestep
    double clear_radius = 0.35;                   // [m], horizontal, vehicle CoM to pallet centre
    double clear_climb = 0.20;                    // [m] above the set-down height
    // the estimate degraded but flyable (Input::degraded): the mission holds where it is
    // (no phase advances, timeouts paused) for at most this long, then aborts [s]
    double degraded_max_s = 12.0;
    // placed: the hook geometry puts the pallet's bottom within this of the place
    // surface (base height - hook_drop - hook_in_loop) while the load has dropped [m]
    double place_z_tol = 0.03;
    double place_dwell = 0.5;                     // [s]
    // the seen pallet (observe_pallet): a re-plan farther than tol_pos during Descend
    // climbs back into FlyToPallet; measurements averaged over this many frames
    int seen_frames = 8;
    double seen_yaw_min = 0.05;                   // [rad] heading changes smaller than this are noise
    // the hook over the handle before the lift (Input::hook): across the loop's plane
    // (its capture is +-2 cm) and along it (+-6 cm), now and lift_lead from now
    double lift_gate_across = 0.008;              // [m]
    double lift_gate_along = 0.03;                // [m]
    double lift_lead = 0.25;                      // [s] the hook's rise from its height in the loop to the bar
    double lift_gate_max_s = 8.0;                 // lift anyway after waiting this long (a miss goes round again)
    double hook_tau = 1.0;                        // low-pass of the hook's offset from the base (the mean tilt) [s]
    int catch_retries = 2;                        // approaches flown again after a miss
    // Release swings the hook out only with the base at its set-down height: a hook left
    // high under the loop's bar (the lighter vehicle rising after the set-down) rises
    // further on its arc and takes the bar again
    double release_z_tol = 0.01;                  // [m]
    double release_dwell = 0.3;                   // [s]
    double release_wait_max_s = 6.0;              // swing anyway after this long
};

struct Input {
    uint64_t now_us = 0;
    double pos[3] = {0, 0, 0};       // estimated base CoM {W}
    double vel[3] = {0, 0, 0};
    double joints[2] = {0, 0};       // [rad]
    bool est_ok = true;              // estimator healthy
    bool link_ok = true;             // operator link alive (failsafe module's view)
    double thrust_z = 0.0;           // vertical component of the collective thrust [N]
    double accel_z = 0.0;            // estimated vertical acceleration [m/s^2] (0: unknown)
    int load_flag = -1;              // hook-loaded sensor: -1 none, 0 empty, 1 loaded
    // measured vertical specific force in {W} (IMU f_B rotated by the attitude) [m/s^2];
    // NaN: not measured, g + accel_z is used
    double f_wz = NAN;
    double tau_j2 = NAN;             // joint 2 torque from its servo current [N m] (NaN: none)
    double lever_j2 = 0.0;           // l_2 sin(theta_2): joint 2's lever on a vertical pull at the hook [m]
    // the estimate is usable but not good enough to progress on (est_ok stays true)
    bool degraded = false;
    // the estimator-independent land detector: -1 none (the estimate decides), 0 flying, 1 landed
    int ground_contact = -1;
    // the hook point estimated {W} (forward kinematics of the estimate) and its velocity
    // (hook Jacobian times the estimated velocities); NaN: unknown, the lift is not gated
    double hook[3] = {NAN, NAN, NAN};
    double hook_vel[3] = {NAN, NAN, NAN};
};

struct Output {
    double pos[3] = {0, 0, 0};       // position setpoint {W}
    double vel[3] = {0, 0, 0};       // velocity feed-forward
    double yaw = 0.0;
    double joints[2] = {0, 0};       // joint targets [rad]
    Phase phase = Phase::Idle;
    Abort abort = Abort::None;
    bool armed = false;              // rotors commanded (false: motors off)
    bool loaded = false;             // the hook carries the pallet (sensed or inferred)
    bool success = false;            // the last mission ended in Done without an abort
    double load_mass = 0.0;          // supported mass over the empty-hook baseline [kg]
};

enum class StartResult : uint8_t { Ok, Busy, BadDescription, NotReady };

class Mission {
public:
    explicit Mission(const Config &cfg = Config()) : cfg_(cfg) {}
    // Only from Idle or Done (on the ground). The current estimate is home.
    StartResult start(const Description &d, const Input &in);
    void abort_command();
    const Output &step(const Input &in);
    const Output &output() const { return out_; }
    Phase phase() const { return out_.phase; }
    static bool valid(const Description &d);
    // The pallet as the camera sees it now (LANDING_TARGET, {W}): before the hook goes
    // down (Takeoff, FlyToPallet, Descend) the approach is re-planned onto it; ignored after.
    // True when it moved the plan.
    bool observe_pallet(const double pos[3], double yaw, const Input &in);
    const Description &description() const { return d_; }
    // Whether the next step() reads Input::lever_j2: only the load detector does, and only
    // once it has the empty-hook baseline (taken in Lift), so the caller can skip the
    // forward kinematics behind it before that.
    bool reads_arm_lever() const { return load_.has_baseline(); }
    // The descent rate of Land / AbortLand legs entered from now on (the LAND_SPEED
    // parameter, shared with LAND mode); non-positive or non-finite values are ignored.
    void set_land_speed(double v)
    {
        if (v > 0.0 && v < 1e3) cfg_.land_speed = v;
    }
    double land_speed() const { return cfg_.land_speed; }
    // DO_CHANGE_SPEED in flight: the horizontal transit speed from now on, the leg in
    // progress included (its timeout follows); non-positive or non-finite ignored.
    void set_speed_xy(double v, uint32_t now_us);

private:
    struct Leg {
        double goal[3];
        double speed;
    };
    void enter(Phase p, const Input &in);
    void set_leg(const double goal[3], double speed);
    bool move_setpoint(double dt);   // true once the setpoint is at the goal
    bool slew_joints(double dt);     // true once the joint targets are at their goals
    bool near(const Input &in, const double goal[3], double tol_p, double tol_v) const;
    bool dwell(bool cond, double dt, double need);
    void begin_abort(Abort why, const Input &in);
    // AbortLand: the first of its steps (from `from` on) that applies, with its leg
    enum AbortStep : int { kSetDown = 0, kUnhook = 1, kClimb = 2, kSidestep = 3, kDescend = 4 };
    void abort_step(int from, const Input &in);
    void update_load(const Input &in, double dt);
    bool placed(const Input &in, bool at_goal, double dt);
    bool landed(const Input &in, bool est, double dt);
    void track_hook(const Input &in, double dt, bool steer);
    bool hook_over_handle(const Input &in) const;
    double elapsed(const Input &in) const;

    Config cfg_;
    Description d_{};
    Output out_{};
    Leg leg_{};
    double home_[3] = {0, 0, 0};
    double ground_z_ = 0.0;
    double joint_goal_[2] = {0, 0};
    double timeout_ = 0.0;
    double dwell_t_ = 0.0;
    double link_lost_t_ = 0.0;
    double landed_t_ = 0.0;
    LoadDetector load_;
    LoadConfig load_cfg_;
    double degraded_t_ = 0.0;
    double fine_e_[3] = {0, 0, 0}, fine_v_[3] = {0, 0, 0};  // low-passed error / velocity (fine)
    double seen_sum_[3] = {0, 0, 0};  // running mean of the seen pallet (x, y, heading offset)
    int seen_n_ = 0;
    double hook_off_[2] = {0, 0};    // low-passed hook minus base, horizontal (LowerHook)
    bool hook_off_valid_ = false;
    double wait_t_ = 0.0;            // time waited at a gate (the lift's, the release's)
    int retries_ = 0;                // approaches flown again after a miss
    int sub_ = 0;                    // step within a phase
    Phase abort_from_ = Phase::Idle; // the phase an abort interrupted
    bool abort_hook_in_loop_ = false; // ... with the hook possibly in the loop (decided then)
    double pallet_xy_[2] = {0, 0};   // where the pallet is believed to be (start, under the hook, placed)
    bool abort_req_ = false;
    uint64_t phase_t0_us_ = 0, last_us_ = 0;
    bool have_last_ = false;
};

const char *phase_name(Phase p);
const char *abort_name(Abort a);

}  // namespace ah::mission
