// dxl_status_fuzz.cpp — robustness test of the Dynamixel status-packet parser
// (firmware/src/dynamixel/dxl_protocol.cpp), built with AddressSanitizer and UBSan
// (`make dxl-fuzz`, run by tests/test_dynamixel_fuzz.py).
//
// A deterministic stream of N bytes (default 1,000,000) mixes
//   - valid status packets (random ID, error byte, 0-40 parameters, with FF FF FD
//     runs planted so that byte stuffing is exercised),
//   - the same packets with one bit flipped (a CRC-16 with this polynomial detects
//     every single-bit error, so none of them may come out),
//   - random garbage, including planted false headers with random lengths.
// With a third argument "random" the stream is random bytes only (nothing may come out).
// The parser must deliver exactly the valid packets, in order, with the right
// content, and nothing else; every delivered packet is re-checked with a bitwise CRC
// written here independently of the firmware's table-driven one.
// Exit status 0 = pass; the summary line is parsed by the pytest wrapper.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "dynamixel/dxl_protocol.h"

using namespace ah::dxl;

namespace {

struct Rng {
    uint64_t s;
    uint32_t next()
    {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        return static_cast<uint32_t>(s >> 11);
    }
    uint32_t below(uint32_t n) { return next() % n; }
};

uint16_t crc_bitwise(const uint8_t *d, size_t n)
{
    uint16_t crc = 0;
    for (size_t k = 0; k < n; ++k) {
        crc ^= static_cast<uint16_t>(d[k] << 8);
        for (int b = 0; b < 8; ++b) crc = static_cast<uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x8005 : crc << 1);
    }
    return crc;
}

struct Expected {
    uint8_t id, error;
    uint16_t n;
    uint8_t params[48];
};

constexpr size_t kMaxExpected = 200000;
Expected g_expected[kMaxExpected];
uint8_t g_stream[8u << 20];

}  // namespace

int main(int argc, char **argv)
{
    const size_t total = argc > 1 ? static_cast<size_t>(std::strtoul(argv[1], nullptr, 10)) : 1000000u;
    const uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 0x5eed1234abcdULL;
    if (total + 512 > sizeof g_stream) return 2;
    Rng rng{seed};
    size_t len = 0, n_expected = 0, n_corrupt = 0, n_garbage_bytes = 0;
    const bool only_random = argc > 3 && std::strcmp(argv[3], "random") == 0;
    if (only_random) {
        for (; len < total; ++len) g_stream[len] = static_cast<uint8_t>(rng.next());
        n_garbage_bytes = len;
    }

    while (!only_random && len < total) {
        const uint32_t kind = rng.below(10);
        if (kind < 3) {  // garbage, sometimes with a planted false header
            const uint32_t n = rng.below(40);
            for (uint32_t k = 0; k < n && len < total; ++k) g_stream[len++] = static_cast<uint8_t>(rng.next());
            if (rng.below(3) == 0 && len + 7 < total) {
                const uint8_t fake[7] = {0xFF, 0xFF, 0xFD, 0x00, static_cast<uint8_t>(rng.below(256)),
                                         static_cast<uint8_t>(rng.below(200)), static_cast<uint8_t>(rng.below(2))};
                std::memcpy(g_stream + len, fake, 7);
                len += 7;
            }
            n_garbage_bytes += n;
            continue;
        }
        // a status packet
        uint8_t params[48];
        const uint16_t np = static_cast<uint16_t>(rng.below(41));
        params[0] = static_cast<uint8_t>(rng.below(3) == 0 ? 0x80 | rng.below(8) : rng.below(8));  // error byte
        for (uint16_t k = 0; k < np; ++k) params[1 + k] = static_cast<uint8_t>(rng.next());
        if (np >= 3 && rng.below(3) == 0) {  // plant FF FF FD to force stuffing
            const uint16_t at = static_cast<uint16_t>(1 + rng.below(np - 2));
            params[at] = 0xFF;
            params[at + 1] = 0xFF;
            params[at + 2] = 0xFD;
        }
        uint8_t id = static_cast<uint8_t>(rng.below(kMaxId + 1));
        uint8_t pkt[kMaxPacket];
        const size_t n = build_packet(pkt, sizeof pkt, id, kStatus, params, np + 1u);
        if (n == 0 || len + n >= total + 256) break;
        if (crc_bitwise(pkt, n - 2) != static_cast<uint16_t>(pkt[n - 2] | (pkt[n - 1] << 8))) {
            std::printf("FAIL builder CRC disagrees with the bitwise CRC\n");
            return 1;
        }
        if (kind < 6) {  // one bit flipped: must never come out
            const size_t bit = rng.below(static_cast<uint32_t>(n * 8));
            pkt[bit / 8] = static_cast<uint8_t>(pkt[bit / 8] ^ (1u << (bit % 8)));
            ++n_corrupt;
        } else {
            if (n_expected >= kMaxExpected) break;
            Expected &e = g_expected[n_expected++];
            e.id = id;
            e.error = params[0];
            e.n = np;
            std::memcpy(e.params, params + 1, np);
        }
        std::memcpy(g_stream + len, pkt, n);
        len += n;
    }

    StatusParser parser;
    size_t got = 0, wrong = 0;
    auto check = [&](const StatusPacket &p) {
        // An independent look at what came out: rebuild it and check the CRC bitwise.
        uint8_t body[kMaxPacket];
        body[0] = p.error;
        std::memcpy(body + 1, p.params, p.n_params);
        uint8_t re[kMaxPacket];
        const size_t rn = build_packet(re, sizeof re, p.id, kStatus, body, p.n_params + 1u);
        const bool crc_ok = rn > 0 && crc_bitwise(re, rn - 2) == static_cast<uint16_t>(re[rn - 2] | (re[rn - 1] << 8));
        const Expected *e = got < n_expected ? &g_expected[got] : nullptr;
        const bool match = e && crc_ok && e->id == p.id && e->error == p.error && e->n == p.n_params &&
                           std::memcmp(e->params, p.params, p.n_params) == 0;
        if (!match) {
            if (wrong < 5)
                std::printf("unexpected packet #%zu: id %u err %u n %u\n", got, p.id, p.error, p.n_params);
            ++wrong;
        }
        ++got;
    };
    for (size_t k = 0; k < len; ++k) {
        parser.push(g_stream[k]);
        while (parser.poll()) check(parser.packet());
    }
    while (parser.poll()) check(parser.packet());

    const ParserStats &s = parser.stats();
    std::printf("bytes %zu valid %zu corrupted %zu garbage %zu delivered %zu wrong %zu crc_errors %u bad_frames %u "
                "skipped %u\n",
                len, n_expected, n_corrupt, n_garbage_bytes, got, wrong, s.crc_errors, s.bad_frames, s.bytes_skipped);
    if (wrong != 0 || got != n_expected) {
        std::printf("FAIL\n");
        return 1;
    }
    std::printf("PASS\n");
    return 0;
}
