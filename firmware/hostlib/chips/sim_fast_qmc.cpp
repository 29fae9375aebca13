// sim_fast_qmc.cpp — C++ register model of the QMC5883L magnetometer (QST QMC5883L datasheet,
// register map 9.1-9.2): data X, Y, Z little-endian at 0x00-0x05, status 0x06 (DRDY bit 0, OVL
// bit 1, DOR bit 2), relative temperature 0x07/0x08 (100 LSB/degC), CTRL1 0x09 (MODE, ODR, RNG,
// OSR), CTRL2 0x0A (SOFT_RST bit 7), SET/RESET period 0x0B, 0x0C = 0x01, chip ID 0x0D = 0xFF.
// Host-only (firmware/hostlib): one chip per simulation instance, no heap.
#include "sim_fast_qmc.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "sim_fast_common.h"
#include "../hal/sim_instance.h"

namespace ah::sim {
namespace {

class Qmc5883l : public fast::RegisterDevice<Qmc5883l> {
    friend class fast::RegisterDevice<Qmc5883l>;

public:
    static constexpr uint8_t DATA = 0x00, STATUS = 0x06, TEMP_L = 0x07, CTRL1 = 0x09, CTRL2 = 0x0A, CHIP_ID = 0x0D;
    double field[3] = {2e-5, 0.0, -4e-5};  // [T], chip frame
    double temp_c = 25.0;

    void power_on()
    {
        std::memset(regs, 0, sizeof regs);
        regs[0x0C] = 0x01;
        regs[CHIP_ID] = 0xFF;
    }
    void reset()
    {
        field[0] = 2e-5, field[1] = 0.0, field[2] = -4e-5;
        temp_c = 25.0;
        restart();
        clock = fast::OdrClock();
        power_on();
    }

private:
    fast::OdrClock clock;

    static bool read_only(uint8_t reg) { return reg < CTRL1 || reg == 0x0C || reg == CHIP_ID; }
    void write_register(uint8_t reg, uint8_t value)
    {
        if (reg == CTRL2 && (value & 0x80)) {  // SOFT_RST: every register to its reset value
            power_on();
            return;
        }
        if (!read_only(reg)) regs[reg] = value;
    }
    // reading any data byte clears DRDY and DOR (OVL stays until the next sample)
    void read_block(uint8_t *rx, uint16_t nrx)
    {
        bool data = false;
        for (uint16_t i = 0; i < nrx; ++i) {
            rx[i] = regs[ptr];
            data |= ptr < STATUS;
            ptr = next_pointer(ptr);
        }
        if (data) regs[STATUS] &= 0x02;
    }
    bool tick(uint32_t now_us)  // (true: nothing here refuses)
    {
        static constexpr double kOdr[4] = {10.0, 50.0, 100.0, 200.0};
        static constexpr double kLsbPerGauss[2] = {12000.0, 3000.0};  // RNG 00 +-2 G, 01 +-8 G
        const uint8_t c = regs[CTRL1];
        const double odr = (c & 3) == 1 ? kOdr[(c >> 2) & 3] : 0.0;  // MODE 01 continuous
        if (!clock.due(now_us, odr)) return true;
        const double lsb = 1e-4 / kLsbPerGauss[((c >> 4) & 3) ? 1 : 0];
        bool ovl = false;
        for (int i = 0; i < 3; ++i) {
            const double v = std::nearbyint(field[i] / lsb);
            ovl |= !(v >= -32768.0 && v <= 32767.0);
            fast::put_le(&regs[DATA + 2 * i], fast::quantize(field[i], lsb));
        }
        fast::put_le(&regs[TEMP_L], fast::quantize(temp_c - 25.0, 0.01));
        const uint8_t dor = (regs[STATUS] & 0x01) ? 0x04 : 0x00;  // the last sample was never read
        regs[STATUS] = static_cast<uint8_t>(0x01 | (ovl ? 0x02 : 0x00) | dor);
        return true;
    }
};

struct QmcState {
    Qmc5883l chip;
    QmcState() { chip.reset(); }
};
Qmc5883l &qmc() { return state<QmcState>().chip; }

}  // namespace
}  // namespace ah::sim

using namespace ah::sim;

extern "C" {

void ah_fast_qmc_power_on(void) { qmc().reset(); }

int ah_fast_qmc_set_truth(double x, double y, double z, double temp_c)
{
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(temp_c)) return -1;
    Qmc5883l &c = qmc();
    c.field[0] = x, c.field[1] = y, c.field[2] = z;
    c.temp_c = temp_c;
    return 0;
}

int ah_fast_qmc_transfer(uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx)
{
    if (!fast::buffers_ok(tx, ntx, rx, nrx)) return -1;
    qmc().transfer(now_us, tx, ntx, rx, nrx);
    return 0;
}

int ah_fast_qmc_regs(uint8_t *out) { return out ? fast::copy_regs(qmc(), out) : -1; }

int ah_fast_qmc_poke(uint8_t reg, const uint8_t *data, uint16_t n) { return fast::poke_regs(qmc(), reg, data, n); }

}  // extern "C"
