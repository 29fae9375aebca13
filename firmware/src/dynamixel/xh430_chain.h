// xh430_chain.h — the arm's XH430 servos on one RS485 bus: set-up (ping + model
// check, torque off, Return Delay Time, current-control operating mode, torque on),
// then a fixed-rate cycle (200 Hz by default): SYNC_WRITE Goal Current from the
// commanded joint torques, SYNC_READ Present Current..Temperature, decoded to SI.
// A status packet with the alert bit set triggers a READ of Hardware Error Status in
// the same cycle's spare time. Non-blocking: call step(now) from the main loop.
#pragma once

#include <cstdint>

#include "aerohook/ah_params.h"
#include "dynamixel/dxl_bus.h"
#include "dynamixel/xh430.h"

namespace ah::dxl {

struct ChainConfig {
    uint8_t n_servos = 2;
    uint8_t ids[kMaxServos] = {1, 2};
    // Present Position count at joint angle 0 (mounting offset of each joint).
    int32_t zero_counts[kMaxServos] = {2048, 2048};
    double k_m = 1.402;   // N m/A (eq 3.39)
    double iota = -0.05;  // N m (eq 4.4)
    uint32_t period_us = 5000;
    uint8_t return_delay_code = 0;  // written at set-up; 2 us units
    uint16_t current_limit_raw = xh430::kDefaultCurrentLimit;
    // Goal current falls to zero when set_torque() has not been called for this long.
    uint32_t command_timeout_us = 50000;
    uint32_t setup_retry_us = 100000;
    BusConfig bus;
};

// Takes the servo model (k_m, iota) from the vehicle parameters (params.toml).
void apply_vehicle(ChainConfig &cfg, const ah_vehicle_t &vehicle);

struct JointState {
    double position_rad = 0.0;
    double velocity_rad_s = 0.0;
    double current_a = 0.0;
    double torque_nm = 0.0;  // from the present current through the deadband model
    double voltage_v = 0.0;
    double temperature_c = 0.0;
    int32_t raw_position = 0;
    int32_t raw_velocity = 0;
    int16_t raw_current = 0;
    uint8_t error = 0;           // last status error byte
    uint8_t hardware_error = 0;  // last Hardware Error Status read (addr 70)
    uint32_t stamp_us = 0;       // when the last good reply arrived
    uint32_t good = 0, missed = 0, consecutive_missed = 0;
    bool healthy = false;        // answered within the last 3 cycles
};

enum class ChainPhase : uint8_t { Setup, Running, SetupFailed };

class Xh430Chain {
public:
    explicit Xh430Chain(hal::Uart &uart) : bus_(uart) {}
    // Starts (or restarts) the set-up sequence.
    bool begin(const ChainConfig &cfg, uint32_t now_us);
    void set_torque(uint8_t index, double torque_nm, uint32_t now_us) { set_command(index, torque_nm, false, now_us); }
    // The goal current itself [A] (a controller that already inverted the servo model,
    // eq 4.5, and compensated friction: ah_arm_current); clamped to the current limit.
    void set_current(uint8_t index, double current_a, uint32_t now_us) { set_command(index, current_a, true, now_us); }
    void step(uint32_t now_us);
    // The servo model of eq 4.4-4.5 (identified k_m [N m/A], iota [N m]) from now on.
    void set_torque_model(double k_m, double iota)
    {
        cfg_.k_m = k_m;
        cfg_.iota = iota;
    }
    // Lets go of the bus (handed to a ground tool): no servo counts as healthy or torqued
    // until begin() sets them up again.
    void stop();

    ChainPhase phase() const { return phase_; }
    const JointState &joint(uint8_t index) const { return joints_[index]; }
    int16_t goal_raw(uint8_t index) const { return goal_raw_[index]; }
    uint32_t cycles() const { return cycles_; }
    uint32_t overruns() const { return overruns_; }
    uint16_t model_number(uint8_t index) const { return model_[index]; }
    const Bus &bus() const { return bus_; }

private:
    // a torque [N m] or a current [A] command for servo index, stamped now (NaN: zero)
    void set_command(uint8_t index, double value, bool is_current, uint32_t now_us);
    enum class Step : uint8_t { Ping, TorqueOff, ReturnDelay, Mode, TorqueOn, Idle, SyncWrite, SyncRead, HwError };
    bool start_setup_step(uint32_t now_us);
    void finish_setup_step();
    void start_cycle(uint32_t now_us);
    void decode_state(uint32_t now_us);

    Bus bus_;
    ChainConfig cfg_;
    ChainPhase phase_ = ChainPhase::SetupFailed;
    Step step_ = Step::Idle;
    uint8_t setup_servo_ = 0;
    uint32_t next_cycle_us_ = 0;
    uint32_t retry_at_us_ = 0;
    double torque_cmd_[kMaxServos] = {};
    bool cmd_is_current_[kMaxServos] = {};  // torque_cmd_ holds a current [A] (set_current)
    uint32_t cmd_stamp_us_[kMaxServos] = {};
    bool cmd_seen_[kMaxServos] = {};
    int16_t goal_raw_[kMaxServos] = {};
    uint16_t model_[kMaxServos] = {};
    bool alert_pending_[kMaxServos] = {};
    uint8_t hw_servo_ = 0;
    JointState joints_[kMaxServos];
    uint32_t cycles_ = 0, overruns_ = 0;
    bool overrun_counted_ = false;
};

}  // namespace ah::dxl
