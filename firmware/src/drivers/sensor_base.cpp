// sensor_base.cpp — bounded register access and the common health policy.
#include "drivers/sensor_base.h"

#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::drivers {

AH_FLASHMEM void SensorBase::attach_bus(hal::I2cBus &bus, uint8_t addr, const SensorTiming &timing)
{
    bus_ = &bus;
    addr_ = addr;
    timing_ = timing;
    health_ = SensorHealth{};
    retry_at_us_ = 0;
    tried_ = false;
}

static void account(SensorHealth &h, hal::I2cBus &bus, hal::I2cStatus s)
{
    ++h.transfers;
    if (s == hal::I2cStatus::ok) {
        h.consecutive_failures = 0;
        h.last_good_us = hal::micros();
        return;
    }
    ++h.errors;
    ++h.consecutive_failures;
    h.last_status = static_cast<uint8_t>(s);
    if (s == hal::I2cStatus::bus_stuck) {
        // a slave holds SDA: clock it free so the next transfer can START
        ++h.recoveries;
        (void)bus.recover();
    }
}

hal::I2cStatus SensorBase::read(uint8_t reg, uint8_t *buf, uint16_t n)
{
    if (!bus_) return hal::I2cStatus::bad_arg;
    const hal::I2cStatus s = bus_->read_regs(addr_, reg, buf, n, timing_.timeout_us);
    account(health_, *bus_, s);
    return s;
}

hal::I2cStatus SensorBase::write(uint8_t reg, uint8_t value)
{
    if (!bus_) return hal::I2cStatus::bad_arg;
    const hal::I2cStatus s = bus_->write_reg(addr_, reg, value, timing_.timeout_us);
    account(health_, *bus_, s);
    return s;
}

bool SensorBase::write_verify(uint8_t reg, uint8_t value)
{
    if (write(reg, value) != hal::I2cStatus::ok) return false;
    uint8_t back = 0;
    if (read(reg, &back, 1) != hal::I2cStatus::ok) return false;
    return back == value;
}

bool SensorBase::retry_due(uint32_t now)
{
    if (health_.online) return false;
    if (!tried_) return true;
    return static_cast<int32_t>(now - retry_at_us_) >= 0;
}

void SensorBase::set_online(uint32_t now)
{
    health_.online = true;
    health_.consecutive_failures = 0;
    health_.last_sample_us = now;  // the stale clock starts now
    health_.healthy = true;
}

void SensorBase::begin_attempt()
{
    if (tried_) ++health_.reinits;
    tried_ = true;
}

bool SensorBase::begin_result(bool ok, uint32_t now)
{
    if (ok)
        set_online(now);
    else
        set_offline(now);
    return ok;
}

void SensorBase::set_offline(uint32_t now)
{
    tried_ = true;
    configuring_ = false;
    health_.online = false;
    health_.healthy = false;
    retry_at_us_ = now + timing_.retry_us;
}

AH_FLASHMEM bool SensorBase::set_steps(const ConfigStep *steps, uint8_t n)
{
    if (n > kMaxSteps) return false;
    for (uint8_t i = 0; i < n; ++i) {
        if (steps[i].op == ConfigStep::read_block && steps[i].arg > kBlockMax) return false;
        steps_[i] = steps[i];
    }
    nsteps_ = n;
    return true;
}

SensorBase::StepResult SensorBase::step()
{
    if (cursor_ >= nsteps_) return StepResult::done;
    const ConfigStep &s = steps_[cursor_];
    bool ok = false;
    uint8_t v = 0;
    switch (s.op) {
    case ConfigStep::write: ok = write(s.reg, s.value) == hal::I2cStatus::ok; break;
    case ConfigStep::write_verify: ok = write_verify(s.reg, s.value); break;
    case ConfigStep::expect: ok = read(s.reg, &v, 1) == hal::I2cStatus::ok && (v == s.value || v == s.arg); break;
    case ConfigStep::expect_masked: ok = read(s.reg, &v, 1) == hal::I2cStatus::ok && (v & s.arg) == s.value; break;
    case ConfigStep::poll:
        if (read(s.reg, &v, 1) != hal::I2cStatus::ok) return StepResult::failed;
        ok = (v & s.arg) == s.value;
        if (!ok) return ++tries_ < kPollTries ? StepResult::more : StepResult::failed;
        break;
    case ConfigStep::set_bits:
        ok = read(s.reg, &v, 1) == hal::I2cStatus::ok && write_verify(s.reg, static_cast<uint8_t>(v | s.value));
        break;
    case ConfigStep::read_block: ok = read(s.reg, block_, s.arg) == hal::I2cStatus::ok; break;
    }
    if (!ok) return StepResult::failed;
    tries_ = 0;
    return ++cursor_ >= nsteps_ ? StepResult::done : StepResult::more;
}

AH_FLASHMEM bool SensorBase::run_all_steps()
{
    cursor_ = 0;
    tries_ = 0;
    configuring_ = false;
    for (;;) {
        const StepResult r = step();
        if (r != StepResult::more) return r == StepResult::done;
    }
}

bool SensorBase::offline_step(uint32_t now)
{
    if (!configuring_) {
        if (!retry_due(now)) return false;
        begin_attempt();
        cursor_ = 0;
        tries_ = 0;
        configuring_ = true;
    }
    const StepResult r = step();
    if (r == StepResult::more) return false;
    configuring_ = false;
    if (r == StepResult::failed) {
        set_offline(now);
        return false;
    }
    return true;
}

void SensorBase::evaluate(uint32_t now)
{
    if (!health_.online) {
        health_.healthy = false;
        return;
    }
    const bool failing = health_.consecutive_failures >= kFailLimit;
    const bool stale = now - health_.last_sample_us > timing_.stale_us;
    health_.healthy = !failing && !stale;
    if (!health_.healthy) set_offline(now);
}

}  // namespace ah::drivers
