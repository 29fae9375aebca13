// sensors_api.cpp — extern "C" wrappers over the drivers, the hub and the sim HAL
// for Python (cffi ABI mode). Host-only; the drivers belong to the selected instance.
#include "sensors_api.h"

#include <cstring>

#include "drivers/bmp180.h"
#include "drivers/bmp388.h"
#include "drivers/hmc5883l.h"
#include "drivers/lis3mdl.h"
#include "drivers/lsm6dsox.h"
#include "drivers/mpu6050.h"
#include "drivers/qmc5883l.h"
#include "hal/gpio.h"
#include "hal/hal.h"
#include "hal/i2c.h"
#include "hal/watchdog.h"
#include "sensors/sensor_hub.h"
#include "../hal/sim_hal.h"
#include "../hal/sim_instance.h"

using namespace ah;

namespace {
// the drivers and the hub of one simulated board (hal/sim_instance.h)
struct Drivers {
    drivers::Lsm6dsox lsm;
    drivers::Lis3mdl lis;
    drivers::Mpu6050 mpu;
    drivers::Hmc5883l hmc;
    drivers::Qmc5883l qmc;
    drivers::Bmp388 bmp388;
    drivers::Bmp180 bmp180;
    sensors::SensorHub hub;
};
Drivers &drv() { return sim::state<Drivers>(); }

hal::I2cBus *bus_of(uint8_t port)
{
    return port < hal::kI2cPortCount ? &hal::i2c_bus(static_cast<hal::I2cPort>(port)) : nullptr;
}

drivers::SensorBase *base_of(int kind)
{
    switch (kind) {
    case AH_DRV_LSM6DSOX: return &drv().lsm;
    case AH_DRV_LIS3MDL: return &drv().lis;
    case AH_DRV_MPU6050: return &drv().mpu;
    case AH_DRV_HMC5883L: return &drv().hmc;
    case AH_DRV_QMC5883L: return &drv().qmc;
    case AH_DRV_BMP388: return &drv().bmp388;
    case AH_DRV_BMP180: return &drv().bmp180;
    default: return nullptr;
    }
}

// call f(driver) on the concrete type
template <typename F>
int with_driver(int kind, F f)
{
    switch (kind) {
    case AH_DRV_LSM6DSOX: return f(drv().lsm);
    case AH_DRV_LIS3MDL: return f(drv().lis);
    case AH_DRV_MPU6050: return f(drv().mpu);
    case AH_DRV_HMC5883L: return f(drv().hmc);
    case AH_DRV_QMC5883L: return f(drv().qmc);
    case AH_DRV_BMP388: return f(drv().bmp388);
    case AH_DRV_BMP180: return f(drv().bmp180);
    default: return -1;
    }
}

void copy_health(const drivers::SensorHealth &h, ah_fw_health *o)
{
    o->transfers = h.transfers;
    o->errors = h.errors;
    o->consecutive_failures = h.consecutive_failures;
    o->last_good_us = h.last_good_us;
    o->last_sample_us = h.last_sample_us;
    o->recoveries = h.recoveries;
    o->reinits = h.reinits;
    o->last_status = h.last_status;
    o->online = h.online;
    o->healthy = h.healthy;
}
void copy_imu(const drivers::ImuSample &s, ah_fw_imu *o)
{
    std::memcpy(o->accel, s.accel, sizeof o->accel);
    std::memcpy(o->gyro, s.gyro, sizeof o->gyro);
    o->temp_c = s.temp_c;
    o->t_us = s.t_us;
    o->saturated = s.saturated;
}
void copy_mag(const drivers::MagSample &s, ah_fw_mag *o)
{
    std::memcpy(o->field, s.field, sizeof o->field);
    o->temp_c = s.temp_c;
    o->t_us = s.t_us;
    o->saturated = s.saturated;
}
void copy_baro(const drivers::BaroSample &s, ah_fw_baro *o)
{
    o->pressure_pa = s.pressure_pa;
    o->temp_c = s.temp_c;
    o->t_us = s.t_us;
}
void copy_sel(const sensors::Selection &s, ah_fw_selection *o)
{
    o->active = static_cast<uint8_t>(s.active);
    o->failovers = s.failovers;
    o->failbacks = s.failbacks;
    o->switches = s.switches;
    o->last_switch_us = s.last_switch_us;
}
drivers::SensorTiming timing_of(const ah_fw_drv_config &c, drivers::SensorTiming def)
{
    if (c.timeout_us) def.timeout_us = c.timeout_us;
    if (c.stale_us) def.stale_us = c.stale_us;
    if (c.retry_us) def.retry_us = c.retry_us;
    return def;
}
uint8_t u8(int32_t v) { return static_cast<uint8_t>(v); }
}  // namespace

extern "C" {

uint32_t ah_sim_time_us(void) { return hal::micros(); }
void ah_sim_set_time_us(uint32_t t) { sim::set_time_us(t); }
void ah_sim_advance_us(uint32_t us) { sim::advance_us(us); }
void ah_sim_i2c_set_callback(ah_sim_i2c_cb cb) { sim::set_i2c_callback(cb); }
void ah_sim_i2c_set_fault(uint8_t port, uint8_t addr, int fault) { sim::set_i2c_fault(port, addr, fault); }
void ah_sim_i2c_clear_faults(void) { sim::clear_i2c_faults(); }
void ah_sim_i2c_reset_counters(void) { sim::reset_i2c_counters(); }
void ah_sim_i2c_set_clock(uint8_t port, uint32_t hz)
{
    if (hal::I2cBus *b = bus_of(port)) b->set_clock(hz);
}
void ah_sim_i2c_get_stats(uint8_t port, ah_sim_i2c_stats *out)
{
    const sim::I2cStats s = sim::i2c_stats(port);
    out->transfers = s.transfers;
    out->failures = s.failures;
    out->recoveries = s.recoveries;
    out->busy_us = s.busy_us;
}
int ah_sim_i2c_transfer(uint8_t port, uint8_t addr, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                        uint32_t timeout_us)
{
    hal::I2cBus *b = bus_of(port);
    if (!b) return static_cast<int>(hal::I2cStatus::bad_arg);
    return static_cast<int>(b->transfer(addr, tx, ntx, rx, nrx, timeout_us));
}
int ah_sim_i2c_recover(uint8_t port)
{
    hal::I2cBus *b = bus_of(port);
    return b ? static_cast<int>(b->recover()) : static_cast<int>(hal::I2cStatus::bad_arg);
}

void ah_sim_gpio_mode(uint8_t pin, int mode)
{
    if (mode >= 0 && mode <= 3) hal::gpio_mode(pin, static_cast<hal::PinMode>(mode));
}
void ah_sim_gpio_write(uint8_t pin, int high) { hal::gpio_write(pin, high != 0); }
int ah_sim_gpio_read(uint8_t pin) { return hal::gpio_read(pin) ? 1 : 0; }
void ah_sim_watchdog_start(uint32_t timeout_ms) { hal::watchdog_start(timeout_ms); }
void ah_sim_watchdog_kick(void) { hal::watchdog_kick(); }
int ah_sim_watchdog_expired(void)
{
    return sim::watchdog_running() &&
           hal::micros() - sim::watchdog_last_kick_us() > sim::watchdog_timeout_ms() * 1000u;
}
void ah_sim_watchdog_set_reset_cause(int bitten) { sim::set_watchdog_reset_cause(bitten != 0); }
int ah_sim_watchdog_caused_reset(void) { return hal::watchdog_caused_reset() ? 1 : 0; }

int ah_fw_drv_attach(int kind, uint8_t port, uint8_t addr, const ah_fw_drv_config *c)
{
    hal::I2cBus *b = bus_of(port);
    if (!b || !c) return -1;
    bool ok = false;
    switch (kind) {
    case AH_DRV_LSM6DSOX: {
        drivers::Lsm6dsox::Config k;
        k.odr_code = u8(c->a);
        k.accel_range_g = u8(c->b);
        k.gyro_range_dps = static_cast<uint16_t>(c->c);
        k.timing = timing_of(*c, k.timing);
        ok = drv().lsm.attach(*b, addr, k);
        break;
    }
    case AH_DRV_LIS3MDL: {
        drivers::Lis3mdl::Config k;
        k.range_gauss = u8(c->a);
        k.perf_mode = u8(c->b);
        k.timing = timing_of(*c, k.timing);
        ok = drv().lis.attach(*b, addr, k);
        break;
    }
    case AH_DRV_MPU6050: {
        drivers::Mpu6050::Config k;
        k.accel_range_g = u8(c->a);
        k.gyro_range_dps = static_cast<uint16_t>(c->b);
        k.dlpf_cfg = u8(c->c);
        k.smplrt_div = u8(c->d);
        k.bypass = c->e != 0;
        k.timing = timing_of(*c, k.timing);
        ok = drv().mpu.attach(*b, addr, k);
        break;
    }
    case AH_DRV_HMC5883L: {
        drivers::Hmc5883l::Config k;
        k.gain_code = u8(c->a);
        k.rate_code = u8(c->b);
        k.avg_code = u8(c->c);
        k.timing = timing_of(*c, k.timing);
        ok = drv().hmc.attach(*b, addr, k);
        break;
    }
    case AH_DRV_QMC5883L: {
        drivers::Qmc5883l::Config k;
        k.range_gauss = u8(c->a);
        k.odr_code = u8(c->b);
        k.osr_code = u8(c->c);
        k.timing = timing_of(*c, k.timing);
        ok = drv().qmc.attach(*b, addr, k);
        break;
    }
    case AH_DRV_BMP388: {
        drivers::Bmp388::Config k;
        k.osr_p = u8(c->a);
        k.osr_t = u8(c->b);
        k.iir = u8(c->c);
        k.timing = timing_of(*c, k.timing);
        ok = drv().bmp388.attach(*b, addr, k);
        break;
    }
    case AH_DRV_BMP180: {
        drivers::Bmp180::Config k;
        k.oss = u8(c->a);
        k.timing = timing_of(*c, k.timing);
        ok = drv().bmp180.attach(*b, addr, k);
        break;
    }
    default: return -1;
    }
    return ok ? 0 : -1;
}

int ah_fw_drv_begin(int kind)
{
    return with_driver(kind, [](auto &d) { return d.begin() ? 1 : 0; });
}
int ah_fw_drv_probe(int kind)
{
    return with_driver(kind, [](auto &d) { return d.probe() ? 1 : 0; });
}
int ah_fw_drv_update(int kind)
{
    return with_driver(kind, [](auto &d) { return d.update() ? 1 : 0; });
}
int ah_fw_drv_reset(int kind)
{
    return with_driver(kind, [](auto &d) {
        d.reset();
        return 0;
    });
}
int ah_fw_drv_health(int kind, ah_fw_health *out)
{
    const drivers::SensorBase *b = base_of(kind);
    if (!b || !out) return -1;
    copy_health(b->health(), out);
    return 0;
}
int ah_fw_drv_imu(int kind, ah_fw_imu *out)
{
    if (!out) return -1;
    if (kind == AH_DRV_LSM6DSOX) copy_imu(drv().lsm.sample(), out);
    else if (kind == AH_DRV_MPU6050) copy_imu(drv().mpu.sample(), out);
    else return -1;
    return 0;
}
int ah_fw_drv_mag(int kind, ah_fw_mag *out)
{
    if (!out) return -1;
    if (kind == AH_DRV_LIS3MDL) copy_mag(drv().lis.sample(), out);
    else if (kind == AH_DRV_HMC5883L) copy_mag(drv().hmc.sample(), out);
    else if (kind == AH_DRV_QMC5883L) copy_mag(drv().qmc.sample(), out);
    else return -1;
    return 0;
}
int ah_fw_drv_baro(int kind, ah_fw_baro *out)
{
    if (!out) return -1;
    if (kind == AH_DRV_BMP388) copy_baro(drv().bmp388.sample(), out);
    else if (kind == AH_DRV_BMP180) copy_baro(drv().bmp180.sample(), out);
    else return -1;
    return 0;
}
int ah_fw_drv_lsb(int kind, double out[2])
{
    switch (kind) {
    case AH_DRV_LSM6DSOX: out[0] = drv().lsm.accel_lsb(); out[1] = drv().lsm.gyro_lsb(); return 0;
    case AH_DRV_MPU6050: out[0] = drv().mpu.accel_lsb(); out[1] = drv().mpu.gyro_lsb(); return 0;
    case AH_DRV_LIS3MDL: out[0] = out[1] = drv().lis.lsb_tesla(); return 0;
    case AH_DRV_HMC5883L: out[0] = out[1] = drv().hmc.lsb_tesla(); return 0;
    case AH_DRV_QMC5883L: out[0] = out[1] = drv().qmc.lsb_tesla(); return 0;
    default: return -1;
    }
}

void ah_fw_bmp180_compensate(const uint8_t eeprom[22], int32_t ut, int32_t up, uint8_t oss, int32_t *t_01c,
                             int32_t *p_pa)
{
    const drivers::Bmp180Calib c = drivers::bmp180_parse_calib(eeprom);
    *t_01c = drivers::bmp180_temperature_01c(c, ut);
    *p_pa = drivers::bmp180_pressure_pa(c, ut, up, oss);
}
void ah_fw_bmp388_compensate(const uint8_t nvm[21], uint32_t ut, uint32_t up, double *t_c, double *p_pa)
{
    const drivers::Bmp388Calib c = drivers::bmp388_parse_calib(nvm);
    *t_c = drivers::bmp388_temperature_c(c, ut);
    *p_pa = drivers::bmp388_pressure_pa(c, up, *t_c);
}

int ah_fw_hub_setup(const ah_fw_hub_config *c)
{
    if (!c) return -1;
    sensors::HubConfig k;
    k.lsm_bus = bus_of(c->lsm_port);
    k.gy87_bus = bus_of(c->gy87_port);
    k.lis_bus = bus_of(c->lis_port);
    k.bmp388_bus = bus_of(c->bmp388_port);
    k.lsm_addr = c->lsm_addr;
    k.mpu_addr = c->mpu_addr;
    k.lis_addr = c->lis_addr;
    k.bmp388_addr = c->bmp388_addr;
    std::memcpy(k.R_lsm, c->R_lsm, sizeof k.R_lsm);
    std::memcpy(k.R_mpu, c->R_mpu, sizeof k.R_mpu);
    std::memcpy(k.R_lis, c->R_lis, sizeof k.R_lis);
    std::memcpy(k.R_gy87_mag, c->R_gy87_mag, sizeof k.R_gy87_mag);
    k.return_hold_us = c->return_hold_us;
    return drv().hub.setup(k) ? 0 : -1;
}
void ah_fw_hub_update(void) { drv().hub.update(); }
void ah_fw_hub_output(ah_fw_hub_out *o)
{
    const sensors::HubOutput &h = drv().hub.output();
    copy_imu(h.imu, &o->imu);
    copy_mag(h.mag, &o->mag);
    copy_baro(h.baro, &o->baro);
    o->imu_fresh = h.imu_fresh;
    o->mag_fresh = h.mag_fresh;
    o->baro_fresh = h.baro_fresh;
    o->gy87_mag = static_cast<uint8_t>(h.gy87_mag);
    copy_sel(h.imu_sel, &o->imu_sel);
    copy_sel(h.mag_sel, &o->mag_sel);
    copy_sel(h.baro_sel, &o->baro_sel);
    o->updates = h.updates;
    o->lsm_stuck = h.lsm_stuck;
    o->mpu_stuck = h.mpu_stuck;
    o->lsm_ok = h.lsm_ok;
    o->mpu_ok = h.mpu_ok;
}
int ah_fw_hub_health(int kind, ah_fw_health *out)
{
    const drivers::SensorBase *b = nullptr;
    switch (kind) {
    case AH_DRV_LSM6DSOX: b = &drv().hub.lsm(); break;
    case AH_DRV_LIS3MDL: b = &drv().hub.lis(); break;
    case AH_DRV_MPU6050: b = &drv().hub.mpu(); break;
    case AH_DRV_HMC5883L: b = &drv().hub.hmc(); break;
    case AH_DRV_QMC5883L: b = &drv().hub.qmc(); break;
    case AH_DRV_BMP388: b = &drv().hub.bmp388(); break;
    case AH_DRV_BMP180: b = &drv().hub.bmp180(); break;
    default: return -1;
    }
    if (!out) return -1;
    copy_health(b->health(), out);
    return 0;
}

}  // extern "C"
