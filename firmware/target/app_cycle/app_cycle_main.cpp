// app_cycle_main.cpp — CPU cost of the flight application's scheduler passes on the
// Cortex-M7 under qemu (mps2-an500, -icount shift=0; `make app-cycle`). Prints
// figures, never gates.
//
// FlightApp runs against minimal fakes: an I2C bus where only the LSM6DSOX answers
// (a register image with data always ready), a UART whose servos never answer, a
// PWM timer that accepts everything, no MAVLink link. So a pass is: hub update
// (one IMU burst read), estimator predict, the chain's set-up retries, ESC update,
// the node's update; the 500 Hz control step runs disarmed (reset path). The armed
// controller's ah_uam_step is measured on its own (called as FlightApp calls it),
// since arming needs the whole pre-arm chain (camera, battery, every sensor).
// Bus time is not counted (the LPI2C moves the bytes while the CPU waits).
#include <cstdio>
#include <cstring>

#include "aerohook/ah_uam_ctrl.h"
#include "app/flight_app.h"
#include "app/vehicle_default.h"
#include "hal/hal.h"

#include "../mps2_an500/bench_hal.h"

namespace {
using ah::bench::g_now_us;

class ImuOnlyBus final : public ah::hal::I2cBus {
public:
    uint8_t lsm[256] = {};
    ah::hal::I2cStatus transfer(uint8_t a, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                                uint32_t) override
    {
        if (a != 0x6A) return ah::hal::I2cStatus::nak;
        uint8_t p = ntx ? tx[0] : ptr_;
        for (uint16_t i = 1; i < ntx; ++i) {
            uint8_t reg = static_cast<uint8_t>(p + i - 1);
            lsm[reg] = tx[i];
            if (reg == 0x12) lsm[reg] &= 0xFE;  // SW_RESET completes at once
        }
        if (ntx > 1) p = static_cast<uint8_t>(p + ntx - 1);
        for (uint16_t i = 0; i < nrx; ++i) rx[i] = lsm[static_cast<uint8_t>(p + i)];
        ptr_ = p;
        return ah::hal::I2cStatus::ok;
    }
    ah::hal::I2cStatus recover() override { return ah::hal::I2cStatus::ok; }
    void set_clock(uint32_t) override {}

private:
    uint8_t ptr_ = 0;
};

class SilentUart final : public ah::hal::Uart {
public:
    bool begin(const ah::hal::UartConfig &c) override
    {
        baud_ = c.baud;
        return true;
    }
    uint32_t baud() const override { return baud_; }
    size_t write(const uint8_t *, size_t n) override { return n; }
    size_t write_space() const override { return 1024; }
    bool tx_complete() const override { return true; }
    size_t read(uint8_t *, size_t) override { return 0; }
    size_t available() const override { return 0; }
    void discard_input() override {}

private:
    uint32_t baud_ = 0;
};

class NullPwm final : public ah::hal::Pwm {
public:
    bool configure(uint8_t, uint8_t, float hz) override
    {
        hz_ = hz;
        return true;
    }
    void set_pulse_us(uint8_t, float) override {}
    float frequency_hz(uint8_t) const override { return hz_; }

private:
    float hz_ = 0;
};

ImuOnlyBus g_bus;
SilentUart g_uart;
NullPwm g_pwm;
ah::app::FlightApp g_app(g_uart, g_pwm);
ah_uam_ctrl_t g_ctrl;

void put16(int reg, int16_t v)
{
    g_bus.lsm[reg] = static_cast<uint8_t>(v & 0xFF);
    g_bus.lsm[reg + 1] = static_cast<uint8_t>((v >> 8) & 0xFF);
}
}  // namespace

int main()
{
    g_bus.lsm[0x0F] = 0x6C;  // WHO_AM_I
    g_bus.lsm[0x12] = 0x04;  // IF_INC
    g_bus.lsm[0x1E] = 0x07;  // every data-ready flag
    put16(0x22, 12);         // a small rate on each axis, 1 g on z
    put16(0x24, -7);
    put16(0x26, 3);
    put16(0x2C, 2048);

    ah::app::AppIo io;
    io.lsm_bus = io.gy87_bus = io.lis_bus = io.bmp388_bus = &g_bus;
    ah::app::AppConfig cfg;
    const bool ok = g_app.setup(io, cfg, 0);
    std::printf("app_cycle: FlightApp on the Cortex-M7 (-Os), IMU-only fake bus, bus time excluded; setup %s\n",
                ok ? "ok" : "partial (absent chips and servos, as intended)");
    constexpr int kWarm = 200, kPasses = 2000;
    for (int k = 0; k < kWarm; ++k) {
        g_now_us += 1000;
        g_app.run();
    }
    unsigned long long total = 0, worst = 0;
    for (int k = 0; k < kPasses; ++k) {
        g_now_us += 1000;
        const unsigned long long t0 = ah_test_counter();
        g_app.run();
        const unsigned long long n = ah_test_counter() - t0;
        total += n;
        if (n > worst) worst = n;
    }
    const ah::app::AppCounters &c = g_app.counters();
    std::printf("  pass (disarmed)  %7llu instructions mean, %7llu worst over %d passes (%lu predicts)\n",
                total / kPasses, worst, kPasses, static_cast<unsigned long>(c.predicts));

    ah_vehicle_t v;
    ah_vehicle_default(&v);
    ah_uam_init(&g_ctrl, &v);
    ah_uam_state_t s;
    ah_uam_reset(&s);
    ah_uam_setpoint_t sp;
    std::memset(&sp, 0, sizeof sp);
    sp.p[2] = 1.0;
    const double xi[AH_NQ] = {0.01, -0.02, 0.98, 1, 0, 0, 0, 0.1, -0.2};
    const double nu[AH_NV] = {0.0, 0.0, 0.05, 0.01, 0.0, 0.0, 0.0, 0.0};
    ah_uam_output_t out;
    const unsigned long long t0 = ah_test_counter();
    constexpr int kCtrl = 200;
    int bad = 0;
    for (int k = 0; k < kCtrl; ++k) bad += ah_uam_step(&g_ctrl, &s, &sp, xi, nu, 0.002, 16.0, &out) != AH_OK;
    const unsigned long long ctrl = (ah_test_counter() - t0) / kCtrl;
    std::printf("  ah_uam_step      %7llu instructions per call (500 Hz when armed)%s\n", ctrl, bad ? " FAILED" : "");
    std::printf("  at 600 MHz and ~1 instruction per cycle: %.1f %% of the 1 ms period disarmed, +%.1f %% armed\n",
                total / kPasses / 6000.0, ctrl / 12000.0);
    return 0;
}
