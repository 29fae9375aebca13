// flight_mission.cpp — FlightApp's side of the pick-and-place mission: the mission's
// inputs from the estimate and the servos, uploads and commands from the node, the
// pallet the mission flies to, its status report and its step (it owns the setpoint
// while it flies).
#include "app/flight_app.h"

#include <cmath>

#include "app/flight_app_internal.h"
#include "mavlink/text.h"

namespace ah::app {

void FlightApp::mission_input(const double xi[AH_NQ], const double nu[AH_NV], uint32_t now_us, mission::Input &in)
{
    if (!mission_clock_init_) {
        mission_clock_us_ = 1;
        mission_clock_init_ = true;
    } else {
        mission_clock_us_ += static_cast<uint32_t>(now_us - mission_last_us_);
    }
    mission_last_us_ = now_us;
    in.now_us = mission_clock_us_;
    bool finite = true;
    for (int i = 0; i < 3; ++i) {
        in.pos[i] = xi[i];
        in.vel[i] = nu[i];
        finite = finite && std::isfinite(xi[i]) && std::isfinite(nu[i]);
    }
    in.joints[0] = xi[7];
    in.joints[1] = xi[8];
    const uint8_t fs = node_.failsafe_active();
    const mission::Health health = mission_health(xi, nu);
    in.est_ok = finite && health != mission::Health::Lost;
    in.degraded = health == mission::Health::Degraded;
    in.link_ok = !(fs & (mav::kFsGcsHold | mav::kFsGcsLand));
    // the supported mass is T_z / f_Wz (mission/load_detector.h): the collective thrust's
    // vertical share of the last control step here, f_Wz from the IMU in mission_sense
    const double qx = xi[4], qy = xi[5];
    in.thrust_z = have_control_ ? diag_.ctrl.wrench[0] * (1.0 - 2.0 * (qx * qx + qy * qy)) : NAN;
    in.accel_z = 0.0;
    in.load_flag = -1;
    mission_sense(xi, nu, in);  // measured f_Wz, joint-2 torque, the land detector, the hook
}

// The node has decoded / ACKed them; the mission rules decide the rest.
void FlightApp::mission_commands(uint32_t now_us)
{
    mav::CommandOutputs &cmd = node_.outputs_mut();
    if (cmd.mission.fresh) {
        cmd.mission.fresh = false;
        const mav::MissionUpload &u = cmd.mission;
        mission::Description d = mission_desc_;
#define AH_FROM_UPLOAD_V3(f) for (int k = 0; k < 3; ++k) d.f[k] = u.desc.f[k];
#define AH_FROM_UPLOAD_S(f) d.f = u.desc.f;
        AH_MISSION_UPLOAD_FIELDS(AH_FROM_UPLOAD_V3, AH_FROM_UPLOAD_S)
#undef AH_FROM_UPLOAD_V3
#undef AH_FROM_UPLOAD_S
        const mission::Description defaults{};
        // exactly 0 asks for the default; anything else (negative, NaN) goes to the checks
        if (d.pallet_mass == 0.0) d.pallet_mass = defaults.pallet_mass;
        if (d.speed_xy == 0.0) d.speed_xy = defaults.speed_xy;
        const bool running = mission_.phase() != mission::Phase::Idle && mission_.phase() != mission::Phase::Done;
        if (running) {
            node_.statustext(MAV_SEVERITY_WARNING, "Mission refused: one is running");
        } else if (!mission::Mission::valid(d)) {
            // the previous description is dropped too: a start must never fly an older
            // mission than the one the operator last sent
            mission_loaded_ = false;
            node_.statustext(MAV_SEVERITY_WARNING, "Mission refused: invalid description");
            report_mission(now_us);
        } else {
            mission_desc_ = d;
            mission_loaded_ = true;
            node_.statustext(MAV_SEVERITY_INFO, "Mission accepted");
            report_mission(now_us);
        }
    }
    if (cmd.mission_speed_xy > 0.0f) {  // ACKed by the node: the running mission's transit speed
        mission_.set_speed_xy(cmd.mission_speed_xy, now_us);
        cmd.mission_speed_xy = 0.0f;
    }
    if (cmd.mission_cmd == mav::MissionCommand::None) return;
    const mav::MissionCommand c = cmd.mission_cmd;
    cmd.mission_cmd = mav::MissionCommand::None;
    if (c == mav::MissionCommand::Abort) {
        mission_.abort_command();
        return;
    }
    double xi[AH_NQ], nu[AH_NV];
    current_state(xi, nu);
    mission::Input in;
    mission_input(xi, nu, now_us, in);
    const mission::Description d = seen_or_planned_pallet(cmd.seen_pallet, now_us);
    const mission::StartResult r = mission_.start(d, in);
    seen_pallet_said_ = false;
    if (r != mission::StartResult::Ok) {
        node_.statustext(MAV_SEVERITY_WARNING, r == mission::StartResult::Busy ? "Mission start failed: busy"
                                               : r == mission::StartResult::BadDescription
                                                   ? "Mission start failed: description"
                                                   : "Mission start failed: estimate or link");
    }
}

// The pallet the mission flies to: the camera's (LANDING_TARGET within the last second, within
// kSeenPalletMaxOffset of the plan: a marker that far off is another object) or the plan's;
// a STATUSTEXT says which.
mission::Description FlightApp::seen_or_planned_pallet(const mav::SeenPallet &sp, uint32_t now_us)
{
    constexpr double kSeenPalletMaxOffset = 1.0;  // [m]
    constexpr double kPi = 3.14159265358979323846;
    mission::Description d = mission_desc_;
    const double dx = sp.pos[0] - d.pallet[0], dy = sp.pos[1] - d.pallet[1];
    if (!sp.valid || now_us - sp.time_us > 1000000u || dx * dx + dy * dy > kSeenPalletMaxOffset * kSeenPalletMaxOffset) {
        node_.statustext(MAV_SEVERITY_INFO, "Mission pallet: plan");
        return d;
    }
    d.pallet[0] = sp.pos[0];
    d.pallet[1] = sp.pos[1];
    // the loop spans x_P: a pallet turned by pi is the same pallet, keep the heading near the plan's
    double dyaw = std::remainder(sp.yaw - d.pallet_yaw, 2.0 * kPi);
    if (dyaw > kPi / 2) dyaw -= kPi;
    if (dyaw < -kPi / 2) dyaw += kPi;
    d.pallet_yaw += dyaw;
    mav::TextBuf t;
    t.add("Mission pallet: camera, moved ").add_num(std::sqrt(dx * dx + dy * dy) * 100.0, 0).add(" cm");
    node_.statustext(MAV_SEVERITY_INFO, t.c_str());
    return d;
}

void FlightApp::report_mission(uint32_t now_us)
{
    const mission::Output &o = mission_.output();
    mav::MissionStatus s;
    s.phase = static_cast<uint8_t>(o.phase);
    s.abort_cause = static_cast<uint8_t>(o.abort);
    s.flags = static_cast<uint8_t>((mission_loaded_ ? 1u : 0u) | (o.loaded ? 2u : 0u) | (o.success ? 4u : 0u));
    s.load_mass = static_cast<float>(o.load_mass);
    node_.report_mission(s);
    mission_report_us_ = now_us;
}

// One mission step at the control rate; true while the mission owns the setpoint.
bool FlightApp::mission_step(const double xi[AH_NQ], const double nu[AH_NV], bool armed, uint32_t now_us)
{
    const mission::Phase before = mission_.phase();
    const bool active = before != mission::Phase::Idle && before != mission::Phase::Done;
    if (active && (!armed || node_.outputs().mode == AH_MODE_LAND)) mission_.abort_command();
    mission::Input in;
    mission_input(xi, nu, now_us, in);
    mission_observe(now_us, in);  // the camera's pallet re-plans the approach
    const mission::Output &o = mission_.step(in);
    if (o.phase != mission_seen_) {
        if (o.phase == mission::Phase::AbortHold) {
            mav::TextBuf t;
            t.add("Mission abort: ").add(mission::abort_name(o.abort));
            node_.statustext(MAV_SEVERITY_WARNING, t.c_str());
        }
        mav::TextBuf t;
        t.add("Mission: ").add(mission::phase_name(o.phase));
        node_.statustext(o.phase == mission::Phase::AbortHold ? MAV_SEVERITY_WARNING : MAV_SEVERITY_INFO, t.c_str());
        if (o.phase == mission::Phase::Done) {
            node_.statustext(o.success ? MAV_SEVERITY_INFO : MAV_SEVERITY_WARNING,
                             o.success ? "Mission result: success" : "Mission result: failed");
        }
        mission_seen_ = o.phase;
        report_mission(now_us);
    } else if (active && now_us - mission_report_us_ >= 1000000u) {
        report_mission(now_us);  // 1 Hz while flying: a ground station that joins late sees it too
    }
    if (o.phase == mission::Phase::Idle || o.phase == mission::Phase::Done) {
        if (active) {
            // landed: motors off, and nothing left that would lift it again
            for (int i = 0; i < 3; ++i) {
                sp_.p[i] = xi[i];
                sp_.v[i] = sp_.a[i] = 0.0;
            }
            node_.disarm("mission landed");
        }
        return false;
    }
    for (int i = 0; i < 3; ++i) {
        sp_.p[i] = o.pos[i];
        sp_.v[i] = o.vel[i];
        sp_.a[i] = 0.0;
    }
    // the mission's short moves clear of the pallet after the fault (relative to the
    // estimate where it stood) are flown; nothing farther from the estimate is
    const double ox = o.pos[0] - xi[0], oy = o.pos[1] - xi[1];
    const bool near_estimate = in.est_ok && o.phase == mission::Phase::AbortLand && ox * ox + oy * oy < 0.25;
    if ((o.abort == mission::Abort::EstimatorFault || !in.est_ok) && !near_estimate) {
        // the horizontal position estimate is drifting: chasing it would tilt the
        // vehicle; damp only the (once-integrated, slower-drifting) horizontal velocity
        // and let the mission's descent run on the barometer-aided height
        for (int i = 0; i < 2; ++i) {
            sp_.p[i] = xi[i];
            sp_.v[i] = 0.0;
        }
    }
    sp_.yaw = o.yaw;
    for (int j = 0; j < AH_NUM_JOINTS; ++j) sp_.joint_target[j] = o.joints[j];
    return true;
}

}  // namespace ah::app
