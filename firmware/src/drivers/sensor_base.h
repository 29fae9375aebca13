// sensor_base.h — what every I2C sensor driver shares: the bus/address pair,
// bounded register access, health bookkeeping and the lost-device retry.
//
// Health policy (same for every driver): a driver is healthy while it is online
// (probed and configured), its last kFailLimit transfers did not all fail and it
// produced a new sample within stale_us. When it turns unhealthy it goes offline
// and re-probes/re-configures every retry_us, so a device that comes back is
// picked up again. Each update() makes at most a few transfers and stops at the
// first failure, so one call never waits longer than one transfer timeout (plus a
// bus recovery after bus_stuck).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/hal.h"
#include "hal/i2c.h"

namespace ah::drivers {

struct SensorHealth {
    uint32_t transfers;             // transfers attempted
    uint32_t errors;                // transfers that failed
    uint32_t consecutive_failures;  // failed transfers since the last good one
    uint32_t last_good_us;          // time of the last successful transfer
    uint32_t last_sample_us;        // time of the last new sample
    uint32_t recoveries;            // bus recoveries issued after bus_stuck
    uint32_t reinits;               // probe + configure attempts after the first
    uint8_t last_status;            // hal::I2cStatus of the last failure
    bool online;                    // probed and configured
    bool healthy;
};

// IMU output: specific force in the chip frame [m/s^2] (reads +9.81 on the up
// axis at rest), angular rate [rad/s], die temperature [degC].
struct ImuSample {
    double accel[3];
    double gyro[3];
    double temp_c;
    uint32_t t_us;
    bool saturated;  // some axis at the end of its range
};

// Magnetometer output: magnetic flux density in the chip frame [T].
struct MagSample {
    double field[3];
    double temp_c;  // degC (LIS3MDL; NaN-free 0 when the chip has no sensor)
    uint32_t t_us;
    bool saturated;
};

// Barometer output: static pressure [Pa] and temperature [degC].
struct BaroSample {
    double pressure_pa;
    double temp_c;
    uint32_t t_us;
};

struct SensorTiming {
    uint32_t timeout_us = 1000;  // per transfer
    uint32_t stale_us = 5000;    // no new sample for this long -> unhealthy
    uint32_t retry_us = 20000;   // re-probe period while offline
};

// One step of a driver's probe + configure sequence; each costs at most three
// register transfers, so a lost device can be re-configured one step per update().
struct ConfigStep {
    enum Op : uint8_t {
        write,          // reg <- value
        write_verify,   // reg <- value, read back, compare
        expect,         // read reg: value or arg (an ID register)
        expect_masked,  // read reg: (v & arg) == value
        poll,           // like expect_masked, retried up to kPollTries reads (self-clearing bits)
        set_bits,       // read reg, write it back | value, read back, compare
        read_block,     // read arg bytes from reg into the driver's block buffer
    };
    Op op;
    uint8_t reg;
    uint8_t value;
    uint8_t arg;
};

class SensorBase {
public:
    const SensorHealth &health() const { return health_; }
    bool healthy() const { return health_.healthy; }
    bool online() const { return health_.online; }
    uint8_t address() const { return addr_; }

    static constexpr uint32_t kFailLimit = 3;
    static constexpr uint8_t kMaxSteps = 12;
    static constexpr uint8_t kBlockMax = 24;
    static constexpr uint8_t kPollTries = 8;

protected:
    enum class StepResult : uint8_t { more, done, failed };
    // false when the sequence does not fit (a programming error in the driver)
    bool set_steps(const ConfigStep *steps, uint8_t n);
    template <size_t N>
    bool set_steps(const ConfigStep (&steps)[N])
    {
        return N <= kMaxSteps && set_steps(steps, static_cast<uint8_t>(N));
    }
    StepResult step();
    bool run_all_steps();  // the whole sequence at once (start-up)
    // In update() while offline: when the retry period is due start a new attempt,
    // then run one step per call. True when the sequence has just completed (the
    // caller finishes and calls begin_result()); failures go back to offline.
    bool offline_step(uint32_t now);
    void attach_bus(hal::I2cBus &bus, uint8_t addr, const SensorTiming &timing);
    hal::I2cStatus read(uint8_t reg, uint8_t *buf, uint16_t n);
    hal::I2cStatus write(uint8_t reg, uint8_t value);
    // write, then read back and compare (configuration registers)
    bool write_verify(uint8_t reg, uint8_t value);
    // offline and the retry period has elapsed (or never tried)
    bool retry_due(uint32_t now);
    // bookkeeping around one probe + configure attempt; returns ok
    void begin_attempt();
    bool begin_result(bool ok, uint32_t now);
    void set_online(uint32_t now);
    void set_offline(uint32_t now);
    void sample_taken(uint32_t now) { health_.last_sample_us = now; }
    // a new IMU or magnetometer sample read at now: its time and saturation set, the
    // stale clock restarted
    template <class Sample>
    void publish(Sample &s, bool saturated, uint32_t now)
    {
        s.saturated = saturated;
        s.t_us = now;
        sample_taken(now);
    }
    // recompute health_.healthy; take the driver offline when it failed
    void evaluate(uint32_t now);

    hal::I2cBus *bus_ = nullptr;
    uint8_t addr_ = 0;
    SensorTiming timing_{};
    SensorHealth health_{};
    uint32_t retry_at_us_ = 0;
    bool tried_ = false;
    ConfigStep steps_[kMaxSteps] = {};
    uint8_t nsteps_ = 0, cursor_ = 0, tries_ = 0;
    bool configuring_ = false;
    uint8_t block_[kBlockMax] = {};
};

// little/big-endian 16-bit two's complement
inline int16_t le16(const uint8_t *p) { return static_cast<int16_t>(static_cast<uint16_t>(p[0] | (p[1] << 8))); }
inline int16_t be16(const uint8_t *p) { return static_cast<int16_t>(static_cast<uint16_t>((p[0] << 8) | p[1])); }

// Three consecutive signed 16-bit axes at p (x, y, z; little- or big-endian, as the
// chip's data registers hold them) times lsb into out. True when one of them sits at
// the end of the 16-bit range (INT16_MIN or INT16_MAX: the axis is saturated).
inline bool axes16(const uint8_t *p, bool big_endian, double lsb, double out[3])
{
    bool sat = false;
    for (int i = 0; i < 3; ++i) {
        const int16_t r = big_endian ? be16(p + 2 * i) : le16(p + 2 * i);
        sat = sat || r == INT16_MAX || r == INT16_MIN;
        out[i] = r * lsb;
    }
    return sat;
}

// One full-scale setting a chip offers: the range as configured (g, dps, gauss), the
// register code that selects it and one LSB in the driver's output unit.
struct FullScale {
    uint16_t range;
    uint8_t code;
    double lsb;
};

// The table's entry for range; nullptr when the chip has no such setting.
template <size_t N>
const FullScale *find_scale(const FullScale (&table)[N], uint16_t range)
{
    for (size_t i = 0; i < N; ++i)
        if (table[i].range == range) return &table[i];
    return nullptr;
}

// What every driver's begin / configure / reset, the offline pass of update() and its
// sample share. Driver (the derived class) may provide finish(): the step after its
// configuration sequence (parse the calibration it read, start the conversion state
// machine), false when what it read is unusable; a driver with nothing to parse keeps
// this one. A driver that hides its own finish() befriends this class.
//
// probe() checks the chip's ID; begin() probes and configures at once (start-up:
// bounded, no delays), configure() runs the whole sequence, reset() drops the driver
// offline; a lost device is re-probed and re-configured by update(), one step (<= 3
// register transfers) per call.
template <class Driver, class Sample>
class SensorDriver : public SensorBase {
public:
    // probe + configure (bounded, no delays); online when it succeeded
    bool begin()
    {
        begin_attempt();
        const uint32_t now = hal::micros();
        return begin_result(configure(), now);
    }
    // the whole configuration sequence at once, then finish()
    bool configure() { return run_all_steps() && self().finish(); }
    // drop offline: the next update() re-probes and reconfigures
    void reset() { set_offline(hal::micros() - timing_.retry_us); }
    const Sample &sample() const { return sample_; }

protected:
    bool finish() { return true; }
    // The start of update(): while offline, one re-probe / re-configure step (the
    // driver goes online when its sequence completes and finish() accepts it). True
    // when the driver was offline: update() then has nothing to read.
    bool offline_pass()
    {
        if (online()) return false;
        const uint32_t t = hal::micros();
        if (offline_step(t)) begin_result(self().finish(), t);
        evaluate(hal::micros());
        return true;
    }
    // The end of an IMU's or magnetometer's update(): when ready (the read succeeded
    // and the status said new data) decode() converts the bytes into sample_ and
    // returns whether an axis saturated; the sample is then published at the time it
    // was taken. The health is evaluated either way; true when a new sample was taken.
    template <class Decode>
    bool take_sample(bool ready, Decode decode)
    {
        if (ready) {
            const bool sat = decode();
            publish(sample_, sat, hal::micros());
        }
        evaluate(hal::micros());
        return ready;
    }
    // A chip whose data follow its status register: one burst of n bytes from it (the
    // status first). True when the read succeeded and one of ready's bits is set.
    bool read_burst_when_ready(uint8_t status_reg, uint8_t ready, uint8_t *b, uint16_t n)
    {
        return read(status_reg, b, n) == hal::I2cStatus::ok && (b[0] & ready);
    }
    // A chip whose data registers do not follow its status register: the status (into
    // st), then n data bytes from data_reg when one of ready's bits is set. True when
    // both reads succeeded and the data is new.
    bool read_when_ready(uint8_t status_reg, uint8_t ready, uint8_t &st, uint8_t data_reg, uint8_t *b, uint16_t n)
    {
        return read(status_reg, &st, 1) == hal::I2cStatus::ok && (st & ready) &&
               read(data_reg, b, n) == hal::I2cStatus::ok;
    }
    // an ID register holds the chip's ID
    bool probe_id(uint8_t reg, uint8_t id)
    {
        uint8_t v = 0;
        return read(reg, &v, 1) == hal::I2cStatus::ok && v == id;
    }
    Sample sample_{};

private:
    Driver &self() { return static_cast<Driver &>(*this); }
};

// An accelerometer + gyroscope: its sample and the scales of one LSB.
template <class Driver>
class ImuDriver : public SensorDriver<Driver, ImuSample> {
public:
    double accel_lsb() const { return accel_lsb_; }  // m/s^2 per LSB
    double gyro_lsb() const { return gyro_lsb_; }    // rad/s per LSB

protected:
    double accel_lsb_ = 0, gyro_lsb_ = 0;
};

// A magnetometer: its sample and the scale of one LSB.
template <class Driver>
class MagDriver : public SensorDriver<Driver, MagSample> {
public:
    double lsb_tesla() const { return lsb_; }

protected:
    double lsb_ = 0;
};

// A barometer: its calibration (read from the chip's NVM / EEPROM by the last
// configuration step, parsed by the driver's finish()) and the start of the
// conversion its state machine is waiting for.
template <class Driver, class Calib>
class BaroDriver : public SensorDriver<Driver, BaroSample> {
public:
    const Calib &calib() const { return calib_; }

protected:
    Calib calib_{};
    uint32_t started_us_ = 0;
};

}  // namespace ah::drivers
