// bus_probe.h — where are the servos? When the chain's set-up fails at the bus rate,
// PING the configured IDs (and ID 1, the factory ID) at every standard Dynamixel rate
// the UART can make, the factory's 57,600 first, so the boot report can say "servo 1
// answers at 57600 bps: run aerohook servo setup" instead of failing silently.
//
// Non-blocking like the chain: start(), then step(now) every pass until it returns
// true. The UART is re-begun at each rate and left at the last one: the caller
// re-begins it at the bus rate afterwards.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dynamixel/dxl_bus.h"
#include "hal/uart.h"

namespace ah::dxl {

// Baud Rate register (8) codes of the X series (ROBOTIS e-manual): index = code.
constexpr uint32_t kBaudByCode[] = {9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000, 4500000};
constexpr size_t kNumBaudCodes = sizeof kBaudByCode / sizeof kBaudByCode[0];
// Probe order: the factory rate first, then from fast to slow (4.5 M is skipped when
// the UART cannot make it: the Teensy 4 LPUART's best is 4.8 M).
constexpr uint32_t kProbeOrder[] = {57600, 4000000, 1000000, 2000000, 3000000, 115200, 4500000, 9600};
constexpr size_t kNumProbeRates = sizeof kProbeOrder / sizeof kProbeOrder[0];

// Baud Rate code of a rate, or -1.
int baud_code(uint32_t baud);

struct ProbeHit {
    uint32_t baud = 0;
    uint8_t id = 0;
    uint16_t model = 0;
};

struct ProbeResult {
    static constexpr size_t kMaxHits = 8;
    ProbeHit hits[kMaxHits];
    size_t n_hits = 0;
    uint8_t rates_tried = 0;
    uint32_t duration_us = 0;
};

class BusProbe {
public:
    explicit BusProbe(hal::Uart &uart) : uart_(uart), bus_(uart) {}
    // ids[n]: the IDs the firmware uses; ID 1 (factory) is added when missing.
    bool start(const uint8_t *ids, size_t n, int16_t de_pin, uint32_t now_us);
    // Advances; true once every rate is done (result() then holds what answered).
    bool step(uint32_t now_us);
    bool active() const { return active_; }
    // Abandons a sweep (the UART is handed to someone else).
    void stop() { active_ = false; }
    const ProbeResult &result() const { return res_; }

private:
    bool next_rate(uint32_t now_us);
    bool next_ping(uint32_t now_us);

    hal::Uart &uart_;
    Bus bus_;
    uint8_t ids_[kMaxServos + 1] = {};
    size_t n_ids_ = 0;
    int16_t de_pin_ = -1;
    size_t rate_ = 0, id_ = 0;
    uint32_t start_us_ = 0;
    bool active_ = false;
    ProbeResult res_;
};

}  // namespace ah::dxl
