// bus_probe.cpp — PING sweep over the standard rates (see bus_probe.h).
#include "dynamixel/bus_probe.h"
#include "hal/flashmem.h"

namespace ah::dxl {

AH_FLASHMEM int baud_code(uint32_t baud)
{
    for (size_t c = 0; c < kNumBaudCodes; ++c)
        if (kBaudByCode[c] == baud) return static_cast<int>(c);
    return -1;
}

AH_FLASHMEM bool BusProbe::start(const uint8_t *ids, size_t n, int16_t de_pin, uint32_t now_us)
{
    if (n > kMaxServos) return false;
    n_ids_ = 0;
    bool has_factory = false;
    for (size_t k = 0; k < n; ++k) {
        if (ids[k] > kMaxId) return false;
        ids_[n_ids_++] = ids[k];
        has_factory = has_factory || ids[k] == 1;
    }
    if (!has_factory) ids_[n_ids_++] = 1;
    de_pin_ = de_pin;
    res_ = ProbeResult{};
    // the factory Return Delay Time (500 us) until proven otherwise; one retry per PING
    BusConfig bc;
    bc.return_delay_us = 500;
    bc.retries = 1;
    bus_.configure(bc);
    bus_.abort();  // a sweep cut short by the pass-through left a transaction behind
    rate_ = 0;
    start_us_ = now_us;
    active_ = true;
    return next_rate(now_us);
}

// Opens the UART at the next rate it can make and PINGs the first ID; false when done.
AH_FLASHMEM bool BusProbe::next_rate(uint32_t now_us)
{
    while (rate_ < kNumProbeRates) {
        hal::UartConfig uc;
        uc.baud = kProbeOrder[rate_];
        uc.rs485_de_pin = de_pin_;
        if (uart_.begin(uc)) {
            ++res_.rates_tried;
            id_ = 0;
            if (next_ping(now_us)) return true;
        }
        ++rate_;
    }
    active_ = false;
    res_.duration_us = now_us - start_us_;
    return false;
}

AH_FLASHMEM bool BusProbe::next_ping(uint32_t now_us)
{
    bus_.acknowledge();
    while (id_ < n_ids_) {
        if (bus_.start_ping(ids_[id_], now_us)) return true;
        ++id_;
    }
    return false;
}

AH_FLASHMEM bool BusProbe::step(uint32_t now_us)
{
    if (!active_) return true;
    const BusState s = bus_.poll(now_us);
    if (s == BusState::Busy) return false;
    if (s == BusState::Done) {
        const Reply &r = bus_.reply(0);
        if (r.received && r.len >= 2 && res_.n_hits < ProbeResult::kMaxHits) {
            ProbeHit &h = res_.hits[res_.n_hits++];
            h.baud = kProbeOrder[rate_];
            h.id = r.id;
            h.model = static_cast<uint16_t>(r.data[0] | (r.data[1] << 8));
        }
    }
    ++id_;
    if (next_ping(now_us)) return false;
    ++rate_;
    return !next_rate(now_us);
}

}  // namespace ah::dxl
