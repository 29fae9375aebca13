// sim_fast_common.h — what the C++ register-chip models (sim_fast_chips.cpp, sim_fast_baro.cpp,
// sim_fast_qmc.cpp) share: the register-file device (a register pointer set by the first byte
// written, the output data rate clock, the output codes) and the glue between the chips, the
// sim I2C bus and their extern "C" surfaces. Host-only (firmware/hostlib), C++, not
// part of any C surface: Python never reads this header. No heap, no state of its own.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include "../hal/sim_hal.h"

namespace ah::sim::fast {

constexpr uint8_t kOff = 0xFF;  // a chip's bus address when it is off the bus (the callback answers)

// A chip's output data rate: a sample is due every 1/odr s from the first access at that
// rate on; missed periods are dropped (the data registers hold the latest sample)
struct OdrClock {
    bool started = false;
    double next_us = 0.0;
    bool due(uint32_t now_us, double odr_hz)
    {
        if (odr_hz <= 0.0) {
            started = false;
            return false;
        }
        const double period = 1e6 / odr_hz;
        const double now = static_cast<double>(now_us);
        if (!started) {
            started = true;
            next_us = now + period;
            return false;
        }
        if (now < next_us) return false;
        next_us += period * (std::floor((now - next_us) / period) + 1.0);
        return true;
    }
};

// A physical value to its nearest 16-bit output code of step lsb (round half to even,
// nearbyint in the default mode), saturated at the two's-complement limits.
inline int16_t quantize(double value, double lsb)
{
    const double q = std::nearbyint(value / lsb);
    if (std::isnan(q)) return 0;
    return q < -32768.0 ? int16_t(-32768) : q > 32767.0 ? int16_t(32767) : static_cast<int16_t>(q);
}

inline void put_le(uint8_t *p, int16_t v)
{
    const uint16_t u = static_cast<uint16_t>(v);
    p[0] = static_cast<uint8_t>(u & 0xFF);
    p[1] = static_cast<uint8_t>(u >> 8);
}

inline void put_be(uint8_t *p, int16_t v)
{
    const uint16_t u = static_cast<uint16_t>(v);
    p[0] = static_cast<uint8_t>(u >> 8);
    p[1] = static_cast<uint8_t>(u & 0xFF);
}

// i2c_bus.RegisterDevice: a 256-byte register file, a register pointer and the transfer.
// Chip (CRTP, a friend) brings tick, write_register and read_block, and may hide
// set_pointer / next_pointer (the defaults: the pointer is the
// sub-address, advancing by one mod 256).
template <class Chip>
class RegisterDevice {
public:
    uint8_t regs[256] = {};
    uint8_t ptr = 0;

    // RegisterDevice.transfer: Chip::tick brings the chip to now_us (false where the
    // chip refuses: the transfer stops there), tx[0] sets the
    // pointer and the other bytes are written from there on, then Chip::read_block reads
    // nrx bytes from the pointer on, with the side effects of reading.
    bool transfer(uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx)
    {
        Chip &chip = static_cast<Chip &>(*this);
        now = now_us;
        if (!chip.tick(now_us)) return false;
        write_from(tx, ntx);
        if (nrx) chip.read_block(rx, nrx);
        return true;
    }

protected:
    int64_t now = 0;  // RegisterDevice.now_us: the time of the transfer under way [us]

    // what RegisterDevice.__init__ sets (the register file is the chip's power_on)
    void restart()
    {
        ptr = 0;
        now = 0;
    }

    void set_pointer(uint8_t sub_address) { ptr = sub_address; }
    static uint8_t next_pointer(uint8_t reg) { return static_cast<uint8_t>(reg + 1); }

    void write_from(const uint8_t *tx, uint16_t ntx)
    {
        if (!ntx) return;
        Chip &chip = static_cast<Chip &>(*this);
        chip.set_pointer(tx[0]);
        for (uint16_t i = 1; i < ntx; ++i) {
            chip.write_register(ptr, tx[i]);
            ptr = chip.next_pointer(ptr);
        }
    }
};

// Where a pair of chips answers on Wire, the second after the first: a wanted address
// above 0x7F, one already taken by other chips on the bus (taken1, taken2) or, for the
// second, the first's own leaves that chip off (kOff).
inline void place_pair(uint8_t want1, uint8_t want2, uint8_t &addr1, uint8_t &addr2, uint8_t taken1 = kOff,
                       uint8_t taken2 = kOff)
{
    const auto available = [taken1, taken2](uint8_t a) { return a <= 0x7F && a != taken1 && a != taken2; };
    addr1 = available(want1) ? want1 : kOff;
    addr2 = available(want2) && want2 != addr1 ? want2 : kOff;
}

// The bus transfers the fast chips may own: the firmware's Wire (port 0), 7-bit addresses.
inline bool on_wire(uint8_t port, uint8_t addr) { return port == 0 && addr <= 0x7F; }

// The bus's answer to a chip's transfer: where the chip refused it
// NAKs the data, and the refusal is counted.
inline int bus_answer(bool ok, uint32_t &refusals)
{
    if (ok) return cb_ok;
    ++refusals;
    return cb_nak_data;
}

// The extern "C" test calls (one transfer straight to a chip): the buffers are there for
// the bytes asked, and the result is 0, or 2 where the chip refused.
inline bool buffers_ok(const uint8_t *tx, uint16_t ntx, const uint8_t *rx, uint16_t nrx)
{
    return (!ntx || tx) && (!nrx || rx);
}
inline int direct_answer(bool ok) { return ok ? 0 : 2; }

// The register file (256 bytes into out) of a chip; its register pointer.
template <class Chip>
int copy_regs(const Chip &chip, uint8_t *out)
{
    std::memcpy(out, chip.regs, sizeof chip.regs);
    return chip.ptr;
}

// Raw bytes into a chip's register file from reg on (a test's stand-in for a different part or
// a corrupted register); -1 past the end of the file.
template <class Chip>
int poke_regs(Chip &chip, uint8_t reg, const uint8_t *data, uint16_t n)
{
    if ((n && !data) || reg + n > 256) return -1;
    if (n) std::memcpy(&chip.regs[reg], data, n);
    return 0;
}

}  // namespace ah::sim::fast
