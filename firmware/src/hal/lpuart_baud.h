// lpuart_baud.h — what the i.MX RT1062 LPUART (Teensy 4) can make of a baud rate:
// baud = 24 MHz / (OSR * SBR), OSR 4..32, SBR 1..8191 (i.MX RT1060 reference manual, LPUART BAUD register).
// Portable so the host UART rejects exactly the rates the Teensy cannot make.
#pragma once

#include <cstdint>

namespace ah::hal {

constexpr uint32_t kLpuartClockHz = 24000000u;

// Relative error of the best achievable rate, in parts per million.
inline uint32_t lpuart_baud_error_ppm(uint32_t baud)
{
    if (baud == 0) return 1000000u;
    uint64_t best = ~0ull;
    for (uint32_t osr = 4; osr <= 32; ++osr) {
        uint32_t sbr = (kLpuartClockHz + (osr * baud) / 2) / (osr * baud);
        if (sbr < 1) sbr = 1;
        if (sbr > 8191) sbr = 8191;
        const uint64_t actual = kLpuartClockHz / (static_cast<uint64_t>(osr) * sbr);
        const uint64_t diff = actual > baud ? actual - baud : baud - actual;
        const uint64_t ppm = diff * 1000000ull / baud;
        if (ppm < best) best = ppm;
    }
    return static_cast<uint32_t>(best);
}

// UARTs tolerate a few percent; we require 3 %.
inline bool lpuart_baud_ok(uint32_t baud) { return lpuart_baud_error_ppm(baud) <= 30000u; }

}  // namespace ah::hal
