// sensor_cycle_main.cpp — instruction count of the sensor drivers and the hub on
// the Cortex-M7 under qemu (mps2-an500, -icount shift=0; `make sensor-cycle`).
//
// The real drivers and SensorHub run against an in-memory fake I2C bus: a register
// image per address with auto-increment, data-ready flags always set and
// conversions that finish at once, so every call takes its full data path
// (burst read, scaling, compensation). Bus time itself is not counted: on the
// Teensy the LPI2C moves the bytes while the CPU waits in Wire. Prints instruction
// counts per driver read and per hub pass; exits non-zero when a driver fails.
#include <cstdio>
#include <cstring>

#include "drivers/bmp180.h"
#include "drivers/bmp388.h"
#include "drivers/hmc5883l.h"
#include "drivers/lis3mdl.h"
#include "drivers/lsm6dsox.h"
#include "drivers/mpu6050.h"
#include "hal/hal.h"
#include "hal/i2c.h"
#include "sensors/sensor_hub.h"

extern "C" unsigned long long ah_test_counter(void);

namespace {
uint32_t g_now_us = 0;

class FakeBus final : public ah::hal::I2cBus {
public:
    uint8_t regs[128][256];
    bool present[128];

    ah::hal::I2cStatus transfer(uint8_t a, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                                uint32_t) override
    {
        g_now_us += 50;
        if (a > 0x7F || !present[a]) return ah::hal::I2cStatus::nak;
        uint8_t *r = regs[a];
        uint8_t p = ntx ? tx[0] : ptr_[a];
        if (a == 0x1C) p &= 0x7F;  // LIS3MDL auto-increment flag
        for (uint16_t i = 1; i < ntx; ++i) write(a, static_cast<uint8_t>(p + i - 1), tx[i]);
        if (ntx > 1) p = static_cast<uint8_t>(p + ntx - 1);
        for (uint16_t i = 0; i < nrx; ++i) rx[i] = r[static_cast<uint8_t>(p + i)];
        ptr_[a] = p;
        return ah::hal::I2cStatus::ok;
    }
    ah::hal::I2cStatus recover() override { return ah::hal::I2cStatus::ok; }
    void set_clock(uint32_t) override {}

private:
    void write(uint8_t a, uint8_t reg, uint8_t v)
    {
        regs[a][reg] = v;
        if (a == 0x6A && reg == 0x12) regs[a][reg] &= 0xFE;  // LSM6DSOX SW_RESET done
        if (a == 0x77 && reg == 0xF4) regs[a][reg] &= 0xDF;  // BMP180 conversion done (SCO = 0)
        if (a == 0x76 && reg == 0x1B) regs[a][reg] &= 0x0F;  // BMP388 forced -> sleep
    }
    uint8_t ptr_[128] = {};
};

FakeBus g_bus;

void fill16le(uint8_t *p, int16_t v)
{
    p[0] = static_cast<uint8_t>(v & 0xFF);
    p[1] = static_cast<uint8_t>((v >> 8) & 0xFF);
}

void populate()
{
    // g_bus is static: its register images start zeroed
    auto &lsm = g_bus.regs[0x6A];
    lsm[0x0F] = 0x6C;
    lsm[0x1E] = 0x07;
    for (int i = 0; i < 7; ++i) fill16le(&lsm[0x20 + 2 * i], static_cast<int16_t>(1000 * i - 2500));
    auto &mpu = g_bus.regs[0x68];
    mpu[0x75] = 0x68;
    mpu[0x3A] = 0x01;
    for (int i = 0; i < 14; ++i) mpu[0x3B + i] = static_cast<uint8_t>(17 * i);
    auto &lis = g_bus.regs[0x1C];
    lis[0x0F] = 0x3D;
    lis[0x27] = 0x08;
    for (int i = 0; i < 8; ++i) lis[0x28 + i] = static_cast<uint8_t>(31 * i);
    auto &hmc = g_bus.regs[0x1E];
    hmc[0x09] = 0x01;
    hmc[0x0A] = 'H';
    hmc[0x0B] = '4';
    hmc[0x0C] = '3';
    for (int i = 0; i < 6; ++i) hmc[0x03 + i] = static_cast<uint8_t>(i);
    auto &b388 = g_bus.regs[0x76];
    static const uint8_t nvm[21] = {0x23, 0x6B, 0x58, 0x49, 0xF6, 0x5C, 0xFF, 0xCE, 0xF4, 0x23, 0x00,
                                    0xEA, 0x63, 0x6E, 0x79, 0xF3, 0xF6, 0xAA, 0x43, 0x12, 0xC4};
    static const uint8_t data[6] = {0x97, 0x9F, 0x6D, 0x73, 0xD8, 0x85};
    b388[0x00] = 0x50;
    b388[0x03] = 0x70;
    std::memcpy(&b388[0x31], nvm, sizeof nvm);
    std::memcpy(&b388[0x04], data, sizeof data);
    auto &b180 = g_bus.regs[0x77];
    static const int16_t cal[11] = {408, -72, -14383, 32741, 32757, 23153, 6190, 4, -32768, -8711, 2868};
    for (int i = 0; i < 11; ++i) {
        b180[0xAA + 2 * i] = static_cast<uint8_t>((cal[i] >> 8) & 0xFF);
        b180[0xAB + 2 * i] = static_cast<uint8_t>(cal[i] & 0xFF);
    }
    b180[0xD0] = 0x55;
    b180[0xF6] = 0x6C;  // UT 27898 (datasheet); the pressure read reuses F6..F8
    b180[0xF7] = 0xFA;
    static const uint8_t present[] = {0x6A, 0x68, 0x1C, 0x1E, 0x76, 0x77};
    for (uint8_t a : present) g_bus.present[a] = true;
}

int g_failures = 0;

constexpr int kSamples = 50;

// Instructions per completed sample, averaged over kSamples: for the barometers this
// includes every call of the conversion state machine (start, polls, read +
// compensation). step_us is the simulated time between calls.
template <typename D>
unsigned long long count_sample(D &d, const char *name, uint32_t step_us)
{
    if (!d.begin()) ++g_failures;
    int samples = 0, calls = 0;
    const unsigned long long t0 = ah_test_counter();
    while (samples < kSamples && calls < 100 * kSamples) {
        g_now_us += step_us;
        samples += d.update() ? 1 : 0;
        ++calls;
    }
    const unsigned long long n = (ah_test_counter() - t0) / kSamples;
    if (samples < kSamples || !d.healthy()) ++g_failures;
    std::printf("  %-10s %6llu instructions per sample (%d calls per sample)%s\n", name, n, calls / kSamples,
                samples < kSamples ? "  NO SAMPLE" : "");
    return n;
}
}  // namespace

namespace ah::hal {
uint32_t micros() { return g_now_us; }
void debug_write(const char *text) { std::fputs(text, stdout); }
}  // namespace ah::hal

int main()
{
    using namespace ah::drivers;
    populate();
    Lsm6dsox lsm;
    Mpu6050 mpu;
    Lis3mdl lis;
    Hmc5883l hmc;
    Bmp388 b388;
    Bmp180 b180;
    lsm.attach(g_bus, 0x6A, Lsm6dsox::Config{});
    mpu.attach(g_bus, 0x68, Mpu6050::Config{});
    lis.attach(g_bus, 0x1C, Lis3mdl::Config{});
    hmc.attach(g_bus, 0x1E, Hmc5883l::Config{});
    b388.attach(g_bus, 0x76, Bmp388::Config{});
    b180.attach(g_bus, 0x77, Bmp180::Config{});
    std::printf("sensor_cycle: drivers on the Cortex-M7 (-Os), fake bus, bus time excluded\n");
    unsigned long long total = 0;
    total += count_sample(lsm, "LSM6DSOX", 1000);
    total += count_sample(mpu, "MPU6050", 1000);
    total += count_sample(lis, "LIS3MDL", 1000);
    total += count_sample(hmc, "HMC5883L", 1000);
    total += count_sample(b388, "BMP388", 5000);
    total += count_sample(b180, "BMP180", 5000);
    std::printf("  full cycle %6llu instructions (one sample of each of the six sensors)\n", total);
    std::printf("  BMP388 check: %.4f degC %.3f Pa (Bosch BMP3_SensorAPI vector 30.4993, 100876.006)\n", b388.sample().temp_c,
                b388.sample().pressure_pa);
    std::printf("  BMP180 check: %.1f degC (datasheet UT 27898 -> 15.0)\n", b180.sample().temp_c);

    ah::sensors::SensorHub hub;
    ah::sensors::HubConfig cfg;
    cfg.lsm_bus = cfg.gy87_bus = cfg.lis_bus = cfg.bmp388_bus = &g_bus;
    if (!hub.setup(cfg)) {
        std::printf("sensor_cycle: hub setup failed\n");
        return 1;
    }
    constexpr int kPasses = 400;
    const unsigned long long t0 = ah_test_counter();
    for (int i = 0; i < kPasses; ++i) {
        g_now_us += 1000;
        hub.update();
    }
    const unsigned long long n = ah_test_counter() - t0;
    std::printf("  hub pass   %6llu instructions on average over %d passes (IMU + one slow sensor)\n",
                n / kPasses, kPasses);
    if (hub.output().imu_sel.active != ah::sensors::Source::primary) ++g_failures;
    return g_failures ? 1 : 0;
}
