// app_api.cpp — extern "C" lockstep surface of the whole flight application
// (firmware/src/app/flight_app.*) for Python (host/aerohook/sim/sitl.py).
//
// The application runs on the sim HAL: the I2C ports reach the device simulators
// through the callback of sensors_api (ah_sim_i2c_set_callback), the XH430 chain
// talks through a SimUart whose wire Python moves to the servo simulators, the ESC
// outputs land in a SimPwm, and two in-memory MAVLink links stand for the USB
// serial (link 0: telemetry at full rate, GCS) and the Raspberry Pi UART (link 1:
// camera poses). ah_app_advance(us) moves the sim clock and runs the scheduler
// every time a task falls due. Host-only: one application per instance
// (hal/sim_instance.h).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>

#include "app/flight_app.h"
#include "hal/hal.h"
#include "hal/i2c.h"
#include "app_api.h"
#include "app_board.h"
#include "../hal/sim_hal.h"
#include "../hal/sim_instance.h"
#include "../hal/sim_mem_io.h"
#include "../hal/sim_pwm.h"
#include "../hal/sim_uart.h"

using namespace ah;

namespace {

// a link's UART as two queues (sim_mem_io.h)
using MemLink = hostlib::MemLink<1 << 15, 1 << 17>;

constexpr int kLinks = 2;

// The parameter image's non-volatile bytes (the Teensy's EEPROM): outlives the
// application, so a reboot (ah_app_create again) finds what was saved.
using MemStorage = hostlib::MemStorage<2048>;

struct Sim {
    hostlib::SimUart dxl_uart;
    hostlib::SimPwm pwm;
    MemLink links[kLinks];
    app::FlightApp app{dxl_uart, pwm};
};

// the application of one simulated board and what outlives its reboots (hal/sim_instance.h)
struct AppState {
    MemStorage storage;
    uint32_t reboots = 0;
    // what the host feeds in as "hardware" survives a reboot too: the pack voltage the ADC
    // reads, and which state the controller flies on (SITL's truth option)
    double battery_v = 0.0;
    int state_source = 0;
    // a host program's own ports (app_board.h) instead of the memory links and image
    bool own_ports = false;
    hostlib::BoardPorts ports;
    alignas(Sim) unsigned char mem[sizeof(Sim)];
    Sim *sim = nullptr;
    ~AppState()
    {
        if (sim != nullptr) sim->~Sim();
    }
};
AppState &app_state() { return sim::state<AppState>(); }

bool due(uint32_t now, uint32_t at) { return static_cast<int32_t>(now - at) >= 0; }

}  // namespace

extern "C" {


// (Re)creates the application at sim time now_us. reset_cause: 0 power-on, 1 watchdog,
// 2 software (a reboot). The parameter storage is kept (ah_app_storage_clear blanks it).
// Returns 1 when every module accepted its configuration.
int ah_app_create(uint32_t now_us, int reset_cause)
{
    if (reset_cause != 2) {  // a new vehicle, not a reboot of this one
        app_state().battery_v = 0.0;
        app_state().state_source = 0;
    }
    if (app_state().sim != nullptr) app_state().sim->~Sim();
    app_state().sim = new (app_state().mem) Sim();
    sim::set_time_us(now_us);
    app_state().sim->dxl_uart.advance(now_us);
    app::AppIo io;
    io.lsm_bus = &hal::i2c_bus(hal::I2cPort::wire);
    io.gy87_bus = &hal::i2c_bus(hal::I2cPort::wire);
    io.lis_bus = &hal::i2c_bus(hal::I2cPort::wire);
    io.bmp388_bus = &hal::i2c_bus(hal::I2cPort::wire);
    io.reset_cause = reset_cause == 1 ? esc::ResetCause::Watchdog : reset_cause == 2 ? esc::ResetCause::Software
                                                                                     : esc::ResetCause::PowerOn;
    io.storage = &app_state().storage;
    if (app_state().own_ports) {
        const hostlib::BoardPorts &p = app_state().ports;
        for (int k = 0; k < mav::Node::kMaxLinks; ++k) {
            io.links[k] = p.links[k];
            io.link_kinds[k] = p.kinds[k];
        }
        io.n_links = mav::Node::kMaxLinks;
        if (p.storage != nullptr) io.storage = p.storage;
    } else {
        io.links[0] = &app_state().sim->links[0];
        io.link_kinds[0] = mav::LinkKind::Usb;
        io.links[1] = &app_state().sim->links[1];
        io.link_kinds[1] = mav::LinkKind::Companion;
        io.n_links = kLinks;
    }
    app::AppConfig cfg;
    return app_state().sim->app.setup(io, cfg, now_us) ? 1 : 0;
}

// Moves the sim clock us forward, running the scheduler whenever a task is due
// (bus transfers inside a pass take sim time too). Returns the passes run.
uint32_t ah_app_advance(uint32_t us)
{
    if (app_state().sim == nullptr) {
        sim::advance_us(us);
        return 0;
    }
    if (app_state().sim->app.reboot_requested()) {
        // reboot once the caller has taken every byte sent (the COMMAND_ACK among them)
        bool drained = true;
        for (const MemLink &l : app_state().sim->links) drained = drained && l.tx_len == 0;
        if (drained) {
            ++app_state().reboots;
            ah_app_create(hal::micros(), 2);
            ah_app_set_battery(app_state().battery_v);
            ah_app_set_state_source(app_state().state_source);
        }
    }
    Sim &s = *app_state().sim;
    const uint32_t end = hal::micros() + us;
    const uint32_t passes0 = s.app.counters().passes;
    for (;;) {
        s.dxl_uart.advance(hal::micros());
        s.app.run();
        const uint32_t now = hal::micros();
        s.dxl_uart.advance(now);
        if (due(now, end)) break;
        const uint32_t next = s.app.next_due_us();
        if (due(now, next)) continue;  // the pass overran into the next one
        sim::set_time_us(static_cast<int32_t>(next - end) < 0 ? next : end);
        if (static_cast<int32_t>(next - end) >= 0) {
            s.dxl_uart.advance(end);
            break;
        }
    }
    return s.app.counters().passes - passes0;
}

}  // extern "C"

namespace ah::hostlib {
void set_board_ports(const BoardPorts *ports)
{
    app_state().own_ports = ports != nullptr;
    app_state().ports = ports != nullptr ? *ports : BoardPorts{};
}
app::FlightApp *board_app() { return app_state().sim != nullptr ? &app_state().sim->app : nullptr; }
}  // namespace ah::hostlib

extern "C" {

size_t ah_app_storage_image(uint8_t *out, size_t cap)
{
    const MemStorage &m = app_state().storage;
    if (out != nullptr) std::memcpy(out, m.bytes, cap < sizeof m.bytes ? cap : sizeof m.bytes);
    return sizeof m.bytes;
}
int ah_app_storage_set_image(const uint8_t *data, size_t n)
{
    MemStorage &m = app_state().storage;
    if (n > sizeof m.bytes || (n && !data)) return -1;
    m = MemStorage{};
    if (n) std::memcpy(m.bytes, data, n);
    return 0;
}

uint32_t ah_app_reboots(void) { return app_state().reboots; }
void ah_app_storage_clear(void)
{
    app_state().storage = MemStorage{};
    app_state().reboots = 0;
}

// 1 when taken, 0 when refused (non-finite) or no application exists
int ah_app_set_setpoint(const double p[3], double yaw)
{
    return app_state().sim && app_state().sim->app.set_setpoint(p, yaw, hal::micros()) ? 1 : 0;
}
int ah_app_set_joint_target(const double th[2])
{
    return app_state().sim && app_state().sim->app.set_joint_target(th, hal::micros()) ? 1 : 0;
}
void ah_app_set_battery(double volts)
{
    app_state().battery_v = volts;
    if (app_state().sim) app_state().sim->app.set_battery(volts);
}
// 0: the on-board estimator, 1: the external state of ah_app_set_external_state
void ah_app_set_state_source(int src)
{
    app_state().state_source = src;
    if (app_state().sim) app_state().sim->app.set_state_source(src == 1 ? app::StateSource::External : app::StateSource::Estimator);
}
void ah_app_set_external_state(const double xi[9], const double nu[8])
{
    if (app_state().sim) app_state().sim->app.set_external_state(xi, nu);
}

// The controller's feed-forward bits (AH_UAM_FF_BASE | AH_UAM_FF_JOINT), through the
// UAM_FF parameter (FlightApp::set_feedforward); returns the bits now in force, -1
// when no application exists.
int ah_app_set_feedforward(int ff_bits)
{
    if (!app_state().sim) return -1;
    app_state().sim->app.set_feedforward(ff_bits);
    return app_state().sim->app.feedforward();
}

int ah_app_flight_config(ah_app_flight_config_t *o)
{
    std::memset(o, 0, sizeof *o);
    if (!app_state().sim) return 0;
    const ah_uam_ctrl_t &c = app_state().sim->app.controller();
    const ah_ctrl_gains_t &g = c.base;
    std::memcpy(o->att_p, g.att_p, sizeof o->att_p);
    std::memcpy(o->rate_p, g.rate_p, sizeof o->rate_p);
    std::memcpy(o->rate_i, g.rate_i, sizeof o->rate_i);
    std::memcpy(o->rate_d, g.rate_d, sizeof o->rate_d);
    std::memcpy(o->rate_max, g.rate_max, sizeof o->rate_max);
    std::memcpy(o->pos_p, g.pos_p, sizeof o->pos_p);
    std::memcpy(o->vel_p, g.vel_p, sizeof o->vel_p);
    std::memcpy(o->vel_i, g.vel_i, sizeof o->vel_i);
    o->vel_max_xy = g.vel_max_xy;
    o->vel_max_z = g.vel_max_z;
    o->acc_max_xy = g.acc_max_xy;
    o->tilt_max = g.tilt_max;
    o->thrust_max = g.thrust_max;
    std::memcpy(o->jnt_kp, c.arm.kp, sizeof o->jnt_kp);
    std::memcpy(o->jnt_kd, c.arm.kd, sizeof o->jnt_kd);
    std::memcpy(o->jnt_ki, c.arm.ki, sizeof o->jnt_ki);
    std::memcpy(o->jnt_vel_max, c.arm.vel_max, sizeof o->jnt_vel_max);
    std::memcpy(o->jnt_acc_max, c.arm.acc_max, sizeof o->jnt_acc_max);
    o->u_min = c.alloc.u_min;
    o->u_max = c.alloc.u_max;
    o->cam_pos_sigma = app_state().sim->app.estimator_params().cam_pos_sigma;
    o->cam_att_sigma = app_state().sim->app.estimator_params().cam_att_sigma;
    o->land_speed = app_state().sim->app.land_speed();
    o->mission_land_speed = app_state().sim->app.mission().land_speed();
    o->ff = c.ff;
    return 1;
}

void ah_app_diag(ah_app_diag_t *o)
{
    std::memset(o, 0, sizeof *o);
    o->now_us = hal::micros();
    if (!app_state().sim) return;
    const app::FlightApp &a = app_state().sim->app;
    const app::AppDiag &d = a.diag();
    const app::AppCounters &c = a.counters();
    std::memcpy(o->xi, d.xi, sizeof o->xi);
    std::memcpy(o->nu, d.nu, sizeof o->nu);
    std::memcpy(o->pos_std, d.pos_std, sizeof o->pos_std);
    std::memcpy(o->att_std, d.att_std, sizeof o->att_std);
    std::memcpy(o->throttle_ctrl, d.ctrl.throttle, sizeof o->throttle_ctrl);
    std::memcpy(o->throttle_cmd, d.throttle_cmd, sizeof o->throttle_cmd);
    std::memcpy(o->pulse_us, d.pulse_us, sizeof o->pulse_us);
    std::memcpy(o->joint_torque_cmd, d.joint_torque_cmd, sizeof o->joint_torque_cmd);
    std::memcpy(o->q_des, d.ctrl.q_des, sizeof o->q_des);
    std::memcpy(o->joint_ref, d.ctrl.joint_ref, sizeof o->joint_ref);
    for (uint8_t j = 0; j < 2; ++j) {
        o->joint_pos[j] = a.chain().joint(j).position_rad;
        o->joint_vel[j] = a.chain().joint(j).velocity_rad_s;
    }
    o->armed = d.armed;
    o->converged = d.converged;
    o->airborne = d.airborne;
    o->mode = d.mode;
    o->failsafe = d.failsafe;
    o->fs_action = d.fs_action;
    o->ld_landed = d.ld_landed ? 1 : 0;
    o->descent_source = d.descent_source;
    o->esc_forced_min = d.esc_forced_min;
    o->chain_phase = d.chain_phase;
    const sensors::HubOutput &h = a.hub().output();
    o->imu_source = static_cast<int32_t>(h.imu_sel.active);
    o->mag_source = static_cast<int32_t>(h.mag_sel.active);
    o->baro_source = static_cast<int32_t>(h.baro_sel.active);
    o->imu_failovers = h.imu_sel.failovers;
    o->mag_failovers = h.mag_sel.failovers;
    o->baro_failovers = h.baro_sel.failovers;
    o->est_faults = d.est_faults;
    o->passes = c.passes;
    o->imu_samples = c.imu_samples;
    o->predicts = c.predicts;
    o->predict_rejected = c.predict_rejected;
    o->control_steps = c.control_steps;
    o->control_errors = c.control_errors;
    o->mag_updates = c.mag_updates;
    o->baro_updates = c.baro_updates;
    o->camera_updates = c.camera_updates;
    o->encoder_updates = c.encoder_updates;
    o->est_gated = c.est_gated;
    o->est_invalid = c.est_invalid;
    o->late_passes = c.late_passes;
    o->dxl_cycles = a.chain().cycles();
    o->dxl_timeouts = a.chain().bus().stats().timeouts;
    o->cam_late = c.cam_late;
    o->cam_early = c.cam_early;
    o->cam_unstamped = c.cam_unstamped;
    o->cam_delayed = c.cam_delayed;
    o->imu_switches = c.imu_switches;
    o->est_relocks = a.estimator().relocks;
    o->lsm_stuck = h.lsm_stuck ? 1 : 0;
    o->mpu_stuck = h.mpu_stuck ? 1 : 0;
    o->est_pending = a.estimator().acc.n;
    for (int s = 0; s < 5; ++s) {
        o->est_accepted[s] = a.estimator().stats[s].accepted;
        o->est_rejected[s] = a.estimator().stats[s].gated + a.estimator().stats[s].invalid;
    }
}

// MAVLink links: 0 = USB (GCS, telemetry), 1 = companion (camera).
size_t ah_app_link_feed(int link, const uint8_t *data, size_t n)
{
    return (app_state().sim && link >= 0 && link < kLinks) ? app_state().sim->links[link].feed(data, n) : 0;
}
size_t ah_app_link_take_tx(int link, uint8_t *out, size_t cap)
{
    return (app_state().sim && link >= 0 && link < kLinks) ? app_state().sim->links[link].take(out, cap) : 0;
}

// The XH430 chain's RS485 wire.
size_t ah_app_dxl_take_wire(uint8_t *out, size_t cap) { return app_state().sim ? app_state().sim->dxl_uart.take_wire(out, cap) : 0; }
size_t ah_app_dxl_push_rx(const uint8_t *data, size_t n, uint32_t start_us)
{
    return app_state().sim ? app_state().sim->dxl_uart.push_rx(data, n, start_us) : 0;
}
uint32_t ah_app_dxl_baud(void) { return app_state().sim ? app_state().sim->dxl_uart.baud() : 0; }

// What the ESC pins carry: quantised high time [us] and frame rate [Hz].
float ah_app_pwm_pulse_us(int ch) { return app_state().sim ? app_state().sim->pwm.pulse_us(static_cast<uint8_t>(ch)) : 0.0f; }
float ah_app_pwm_frequency_hz(int ch) { return app_state().sim ? app_state().sim->pwm.frequency_hz(static_cast<uint8_t>(ch)) : 0.0f; }

}  // extern "C"
