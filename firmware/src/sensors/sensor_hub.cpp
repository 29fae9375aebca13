// sensor_hub.cpp — driver scheduling, source selection and chip -> body rotation.
#include "sensors/sensor_hub.h"

#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::sensors {
namespace {
void rotate(const double R[9], const double v[3], double out[3])
{
    for (int i = 0; i < 3; ++i) out[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
}
drivers::ImuSample to_body(const drivers::ImuSample &s, const double R[9])
{
    drivers::ImuSample b = s;
    rotate(R, s.accel, b.accel);
    rotate(R, s.gyro, b.gyro);
    return b;
}
drivers::MagSample to_body(const drivers::MagSample &s, const double R[9])
{
    drivers::MagSample b = s;
    rotate(R, s.field, b.field);
    return b;
}
void change(Selection &s, Source to, uint32_t now)
{
    if (s.active == to) return;
    if (s.active == Source::primary && to == Source::fallback) ++s.failovers;
    if (s.active == Source::fallback && to == Source::primary) ++s.failbacks;
    ++s.switches;
    s.active = to;
    s.last_switch_us = now;
}
}  // namespace

void select_source(Selection &s, bool primary_healthy, bool fallback_healthy, uint32_t now, uint32_t hold_us)
{
    if (primary_healthy && !s.primary_ok) s.primary_ok_since_us = now;
    s.primary_ok = primary_healthy;
    if (primary_healthy) {
        const bool settled = now - s.primary_ok_since_us >= hold_us;
        if (s.active != Source::fallback || settled || !fallback_healthy) change(s, Source::primary, now);
    } else if (fallback_healthy) {
        change(s, Source::fallback, now);
    } else {
        change(s, Source::none, now);
    }
}

AH_FLASHMEM bool SensorHub::setup(const HubConfig &cfg)
{
    cfg_ = cfg;
    out_ = HubOutput{};
    slot_ = 0;
    lsm_watch_ = mpu_watch_ = StuckWatch{};
    if (!cfg.lsm_bus || !cfg.gy87_bus || !cfg.lis_bus || !cfg.bmp388_bus) return false;
    bool ok = lsm_.attach(*cfg.lsm_bus, cfg.lsm_addr, cfg.lsm);
    ok = mpu_.attach(*cfg.gy87_bus, cfg.mpu_addr, cfg.mpu) && ok;
    ok = lis_.attach(*cfg.lis_bus, cfg.lis_addr, cfg.lis) && ok;
    ok = hmc_.attach(*cfg.gy87_bus, drivers::Hmc5883l::kAddr, cfg.hmc) && ok;
    ok = qmc_.attach(*cfg.gy87_bus, drivers::Qmc5883l::kAddr, cfg.qmc) && ok;
    ok = bmp388_.attach(*cfg.bmp388_bus, cfg.bmp388_addr, cfg.bmp388) && ok;
    ok = bmp180_.attach(*cfg.gy87_bus, drivers::Bmp180::kAddr, cfg.bmp180) && ok;
    if (!ok) return false;
    lsm_.begin();
    mpu_.begin();  // opens the bypass before the magnetometer is looked for
    lis_.begin();
    detect_gy87_mag();
    bmp388_.begin();
    bmp180_.begin();
    return true;
}

AH_FLASHMEM void SensorHub::detect_gy87_mag()
{
    if (!mpu_.online()) return;
    if (hmc_.begin()) {
        out_.gy87_mag = Gy87Mag::hmc5883l;
    } else if (qmc_.begin()) {
        out_.gy87_mag = Gy87Mag::qmc5883l;
    }
}

bool SensorHub::gy87_mag_healthy() const
{
    switch (out_.gy87_mag) {
    case Gy87Mag::hmc5883l: return hmc_.healthy();
    case Gy87Mag::qmc5883l: return qmc_.healthy();
    case Gy87Mag::unknown: break;
    }
    return false;
}

bool SensorHub::update_gy87_mag()
{
    switch (out_.gy87_mag) {
    case Gy87Mag::hmc5883l: return hmc_.update();
    case Gy87Mag::qmc5883l: return qmc_.update();
    case Gy87Mag::unknown: detect_gy87_mag(); break;
    }
    return false;
}

bool StuckWatch::update(const drivers::ImuSample &s)
{
    const double v[6] = {s.gyro[0], s.gyro[1], s.gyro[2], s.accel[0], s.accel[1], s.accel[2]};
    const bool seen_before = seen;
    bool same = seen;
    for (int k = 0; k < 6; ++k) {
        same = same && v[k] == last[k];
        last[k] = v[k];
    }
    seen = true;
    if (!same) {
        varied = varied || seen_before;
        this->same = 0;
    } else if (this->same < kStuckSamples) {
        ++this->same;
    }
    return this->same >= kStuckSamples;
}

void imu_health(bool lsm_healthy, bool lsm_stuck, bool lsm_varied, bool mpu_healthy, bool mpu_stuck, bool mpu_varied,
                bool &lsm_ok, bool &mpu_ok)
{
    const bool lsm_live = lsm_healthy && !lsm_stuck && lsm_varied;
    const bool mpu_live = mpu_healthy && !mpu_stuck && mpu_varied;
    lsm_ok = lsm_healthy && !(lsm_stuck && mpu_live);
    mpu_ok = mpu_healthy && !(mpu_stuck && lsm_live);
}

void SensorHub::update()
{
    ++out_.updates;
    out_.imu_fresh = out_.mag_fresh = out_.baro_fresh = false;
    const uint32_t hold = cfg_.return_hold_us;

    // active IMU every pass (the primary when nothing is active yet)
    const bool mpu_active = out_.imu_sel.active == Source::fallback;
    bool lsm_new = false, mpu_new = false;
    if (mpu_active)
        mpu_new = mpu_.update();
    else
        lsm_new = lsm_.update();

    // one slow device per pass
    bool lis_new = false, gy_new = false, b388_new = false, b180_new = false;
    switch (slot_) {
    case 0:
        if (mpu_active)
            lsm_new = lsm_.update();
        else
            mpu_new = mpu_.update();
        break;
    case 1:
        if (mag_turn_lis_)
            lis_new = lis_.update();
        else
            gy_new = update_gy87_mag();
        mag_turn_lis_ = !mag_turn_lis_;
        break;
    case 2: b388_new = bmp388_.update(); break;
    default: b180_new = bmp180_.update(); break;
    }
    slot_ = static_cast<uint8_t>((slot_ + 1) % 4);

    const uint32_t now = hal::micros();
    if (lsm_new) out_.lsm_stuck = lsm_watch_.update(lsm_.sample());
    if (mpu_new) out_.mpu_stuck = mpu_watch_.update(mpu_.sample());
    out_.lsm_varied = lsm_watch_.varied;
    out_.mpu_varied = mpu_watch_.varied;
    bool lsm_ok = false, mpu_ok = false;
    imu_health(lsm_.healthy(), out_.lsm_stuck, out_.lsm_varied, mpu_.healthy(), out_.mpu_stuck, out_.mpu_varied,
               lsm_ok, mpu_ok);
    out_.lsm_ok = lsm_ok;
    out_.mpu_ok = mpu_ok;
    select_source(out_.imu_sel, lsm_ok, mpu_ok, now, hold);
    select_source(out_.mag_sel, lis_.healthy(), gy87_mag_healthy(), now, hold);
    select_source(out_.baro_sel, bmp388_.healthy(), bmp180_.healthy(), now, hold);

    if (out_.imu_sel.active == Source::primary && lsm_new) {
        out_.imu = to_body(lsm_.sample(), cfg_.R_lsm);
        out_.imu_fresh = true;
    } else if (out_.imu_sel.active == Source::fallback && mpu_new) {
        out_.imu = to_body(mpu_.sample(), cfg_.R_mpu);
        out_.imu_fresh = true;
    }
    if (out_.mag_sel.active == Source::primary && lis_new) {
        out_.mag = to_body(lis_.sample(), cfg_.R_lis);
        out_.mag_fresh = true;
    } else if (out_.mag_sel.active == Source::fallback && gy_new) {
        out_.mag = to_body(out_.gy87_mag == Gy87Mag::hmc5883l ? hmc_.sample() : qmc_.sample(), cfg_.R_gy87_mag);
        out_.mag_fresh = true;
    }
    if (out_.baro_sel.active == Source::primary && b388_new) {
        out_.baro = bmp388_.sample();
        out_.baro_fresh = true;
    } else if (out_.baro_sel.active == Source::fallback && b180_new) {
        out_.baro = bmp180_.sample();
        out_.baro_fresh = true;
    }
}

}  // namespace ah::sensors
