// xh430_chain.cpp — set-up and the 200 Hz cycle of the arm's servos (see xh430_chain.h).
#include "dynamixel/xh430_chain.h"

#include <cmath>
#include "hal/flashmem.h"

namespace ah::dxl {
namespace {

int32_t le32(const uint8_t *p)
{
    return static_cast<int32_t>(static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
                                (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24));
}
uint16_t le16(const uint8_t *p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
bool after(uint32_t now, uint32_t t) { return static_cast<int32_t>(now - t) >= 0; }

}  // namespace

void apply_vehicle(ChainConfig &cfg, const ah_vehicle_t &vehicle)
{
    cfg.k_m = vehicle.servo_km;
    cfg.iota = vehicle.servo_iota;
}

AH_FLASHMEM bool Xh430Chain::begin(const ChainConfig &cfg, uint32_t now_us)
{
    if (cfg.n_servos == 0 || cfg.n_servos > kMaxServos || cfg.period_us == 0) return false;
    cfg_ = cfg;
    // Until Return Delay Time is written the servos may still wait the factory 500 us.
    BusConfig bc = cfg_.bus;
    if (bc.return_delay_us < 500u) bc.return_delay_us = 500u;
    bus_.configure(bc);
    bus_.abort();  // a restart abandons the transaction of the previous run
    for (uint8_t k = 0; k < kMaxServos; ++k) {
        joints_[k] = JointState{};
        torque_cmd_[k] = 0.0;
        cmd_seen_[k] = false;
        goal_raw_[k] = 0;
        alert_pending_[k] = false;
    }
    phase_ = ChainPhase::Setup;
    setup_servo_ = 0;
    step_ = Step::Ping;
    cycles_ = overruns_ = 0;
    return start_setup_step(now_us);
}

void Xh430Chain::stop()
{
    bus_.abort();
    phase_ = ChainPhase::SetupFailed;
    step_ = Step::Idle;
    for (uint8_t k = 0; k < kMaxServos; ++k) joints_[k].healthy = false;
}

void Xh430Chain::set_command(uint8_t index, double value, bool is_current, uint32_t now_us)
{
    if (index >= cfg_.n_servos) return;
    torque_cmd_[index] = std::isfinite(value) ? value : 0.0;  // NaN commands nothing
    cmd_is_current_[index] = is_current;
    cmd_stamp_us_[index] = now_us;
    cmd_seen_[index] = true;
}

AH_FLASHMEM bool Xh430Chain::start_setup_step(uint32_t now_us)
{
    const uint8_t id = cfg_.ids[setup_servo_];
    uint8_t v;
    switch (step_) {
    case Step::Ping: return bus_.start_ping(id, now_us);
    case Step::TorqueOff: v = 0; return bus_.start_write(id, xh430::kAddrTorqueEnable, &v, 1, now_us);
    case Step::ReturnDelay:
        v = cfg_.return_delay_code;
        return bus_.start_write(id, xh430::kAddrReturnDelay, &v, 1, now_us);
    case Step::Mode: v = xh430::kModeCurrent; return bus_.start_write(id, xh430::kAddrOperatingMode, &v, 1, now_us);
    case Step::TorqueOn: v = 1; return bus_.start_write(id, xh430::kAddrTorqueEnable, &v, 1, now_us);
    default: return false;
    }
}

// Advances the set-up script after a Done transaction; a status error (or a wrong
// model number) fails the set-up, which is retried after setup_retry_us.
AH_FLASHMEM void Xh430Chain::finish_setup_step()
{
    const Reply &r = bus_.reply(0);
    bool ok = r.received && (r.error & 0x7F) == 0;
    if (ok && step_ == Step::Ping) {
        model_[setup_servo_] = le16(r.data);
        ok = model_[setup_servo_] == xh430::kModelNumber;
    }
    if (!ok) {
        phase_ = ChainPhase::SetupFailed;
        return;
    }
    switch (step_) {
    case Step::Ping: step_ = Step::TorqueOff; break;
    case Step::TorqueOff: step_ = Step::ReturnDelay; break;
    case Step::ReturnDelay: step_ = Step::Mode; break;
    case Step::Mode: step_ = Step::TorqueOn; break;
    case Step::TorqueOn:
        if (++setup_servo_ < cfg_.n_servos) {
            step_ = Step::Ping;
        } else {
            step_ = Step::Idle;
            BusConfig bc = cfg_.bus;
            bc.return_delay_us = 2u * cfg_.return_delay_code;
            bus_.configure(bc);
            phase_ = ChainPhase::Running;
        }
        break;
    default: break;
    }
}

void Xh430Chain::start_cycle(uint32_t now_us)
{
    uint8_t data[kMaxServos * 2];
    for (uint8_t k = 0; k < cfg_.n_servos; ++k) {
        const bool fresh = cmd_seen_[k] && static_cast<uint32_t>(now_us - cmd_stamp_us_[k]) <= cfg_.command_timeout_us;
        const double cmd = fresh ? torque_cmd_[k] : 0.0;
        const double amps = cmd_is_current_[k] ? cmd : xh430::current_for_torque(cmd, cfg_.k_m, cfg_.iota);
        goal_raw_[k] = xh430::goal_current_raw(amps, cfg_.current_limit_raw);
        const uint16_t u = static_cast<uint16_t>(goal_raw_[k]);
        data[2 * k] = static_cast<uint8_t>(u & 0xFF);
        data[2 * k + 1] = static_cast<uint8_t>(u >> 8);
    }
    overrun_counted_ = false;
    step_ = Step::SyncWrite;
    if (!bus_.start_sync_write(xh430::kAddrGoalCurrent, 2, cfg_.ids, data, cfg_.n_servos, now_us)) step_ = Step::Idle;
}

void Xh430Chain::decode_state(uint32_t now_us)
{
    for (uint8_t k = 0; k < cfg_.n_servos; ++k) {
        const Reply &r = bus_.reply(k);
        JointState &j = joints_[k];
        if (!r.received || r.len != xh430::kStateLen) {
            ++j.missed;
            ++j.consecutive_missed;
            j.healthy = j.consecutive_missed < 3;
            continue;
        }
        const uint8_t *d = r.data;  // offsets from Present Current (126)
        j.raw_current = static_cast<int16_t>(le16(d + 0));
        j.raw_velocity = le32(d + 2);
        j.raw_position = le32(d + 6);
        j.current_a = j.raw_current * xh430::kAmpPerUnit;
        j.torque_nm = xh430::torque_from_current(j.current_a, cfg_.k_m, cfg_.iota);
        j.velocity_rad_s = j.raw_velocity * xh430::kRadPerSecPerUnit;
        j.position_rad = static_cast<double>(j.raw_position - cfg_.zero_counts[k]) * xh430::kRadPerCount;
        j.voltage_v = le16(d + 18) * xh430::kVoltPerUnit;
        j.temperature_c = d[20] * xh430::kCelsiusPerUnit;
        j.error = r.error;
        if (r.error & kErrAlert) alert_pending_[k] = true;
        j.stamp_us = now_us;
        ++j.good;
        j.consecutive_missed = 0;
        j.healthy = true;
    }
}

void Xh430Chain::step(uint32_t now_us)
{
    const BusState bs = bus_.poll(now_us);
    if (phase_ == ChainPhase::SetupFailed) {
        if (bs == BusState::Busy) return;
        if (retry_at_us_ == 0) retry_at_us_ = now_us + cfg_.setup_retry_us;
        if (!after(now_us, retry_at_us_)) return;
        retry_at_us_ = 0;
        bus_.acknowledge();
        phase_ = ChainPhase::Setup;
        setup_servo_ = 0;
        step_ = Step::Ping;
        if (!start_setup_step(now_us)) phase_ = ChainPhase::SetupFailed;
        return;
    }
    if (phase_ == ChainPhase::Setup) {
        if (bs == BusState::Busy) return;
        if (bs == BusState::Timeout) {
            phase_ = ChainPhase::SetupFailed;
            return;
        }
        if (bs == BusState::Done) {
            finish_setup_step();
            bus_.acknowledge();
            if (phase_ == ChainPhase::Setup && !start_setup_step(now_us)) phase_ = ChainPhase::SetupFailed;
            if (phase_ == ChainPhase::Running) next_cycle_us_ = now_us;
        }
        if (phase_ != ChainPhase::Running) return;
    }

    // Running: SyncWrite -> SyncRead -> (HwError reads) -> Idle until the next period.
    if (bs == BusState::Busy) {
        // still busy when the next cycle is due: count it once per cycle
        if (!overrun_counted_ && after(now_us, next_cycle_us_)) {
            ++overruns_;
            overrun_counted_ = true;
        }
        return;
    }
    if (step_ == Step::SyncWrite) {
        bus_.acknowledge();
        step_ = Step::SyncRead;
        if (!bus_.start_sync_read(xh430::kStateAddr, xh430::kStateLen, cfg_.ids, cfg_.n_servos, now_us)) {
            step_ = Step::Idle;
        }
        return;
    }
    if (step_ == Step::SyncRead) {
        decode_state(now_us);
        bus_.acknowledge();
        ++cycles_;
        step_ = Step::Idle;
        hw_servo_ = 0;
    } else if (step_ == Step::HwError) {
        const Reply &r = bus_.reply(0);
        if (r.received && r.len == 1) joints_[hw_servo_].hardware_error = r.data[0];
        alert_pending_[hw_servo_] = false;
        bus_.acknowledge();
        step_ = Step::Idle;
    }
    if (step_ == Step::Idle) {
        if (after(now_us, next_cycle_us_)) {
            // Keep the phase of the cycle; skip whole periods if we fell behind.
            next_cycle_us_ += cfg_.period_us;
            if (after(now_us, next_cycle_us_)) next_cycle_us_ = now_us + cfg_.period_us;
            start_cycle(now_us);
            return;
        }
        for (uint8_t k = 0; k < cfg_.n_servos; ++k) {
            if (!alert_pending_[k]) continue;
            hw_servo_ = k;
            step_ = Step::HwError;
            if (!bus_.start_read(cfg_.ids[k], xh430::kAddrHardwareError, 1, now_us)) {
                alert_pending_[k] = false;
                step_ = Step::Idle;
            }
            return;
        }
    }
}

}  // namespace ah::dxl
