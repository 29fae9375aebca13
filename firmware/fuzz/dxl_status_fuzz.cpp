// dxl_status_fuzz.cpp — robustness test of the Dynamixel status-packet parser
// (firmware/src/dynamixel/dxl_protocol.cpp), built with AddressSanitizer and UBSan
// (`make dxl-fuzz`, run by tests/firmware/dynamixel/test_dynamixel_fuzz.py).
//
// A deterministic stream of N bytes (default 1,000,000) mixes
//   - valid status packets (random ID, error byte, 0-40 parameters, with FF FF FD
//     runs planted so that byte stuffing is exercised),
//   - the same packets with one bit flipped (a CRC-16 with this polynomial detects
//     every single-bit error, so none of them may come out),
//   - random garbage, including planted false headers with random lengths.
// With a third argument "random" the stream is random bytes only (only chance frames
// may come out); "forge" hands the checker one packet the stream does not hold (it must fail).
// The parser must deliver the valid packets, in order, with the right content, each
// ending at the byte where it ends in the stream; every delivered packet is re-checked
// with a bitwise CRC written here independently of the firmware's table-driven one.
// Random bytes (or a flipped length field) that frame as a packet pass a 16-bit CRC
// with probability 2^-16 (Dynamixel Protocol 2.0, CRC-16/BUYPASS): such a packet is
// legitimate for the parser, so a delivered packet that is not an expected one counts
// as a "chance" match when the stream really holds a header, length and matching CRC
// ending where it came out. The valid packets that chance frame swallowed (those
// overlapping its span) count as "shadowed", not lost.
// Exit status 0 = pass, 1 = fail, 2 = refused arguments (with the reason on stderr);
// the summary line is parsed by the pytest wrapper.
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
    size_t start, end;  // stream offsets of its first and last byte
};

constexpr size_t kMaxExpected = 200000;
Expected g_expected[kMaxExpected];
uint8_t g_stream[8u << 20];

}  // namespace

int main(int argc, char **argv)
{
    char *end = nullptr;
    const unsigned long long total_arg = argc > 1 ? std::strtoull(argv[1], &end, 10) : 1000000u;
    if (argc > 1 && (end == argv[1] || *end != '\0' || argv[1][0] == '-')) {
        std::fprintf(stderr, "dxl_status_fuzz: byte count must be a positive integer, got '%s'\n", argv[1]);
        return 2;
    }
    const uint64_t seed = argc > 2 ? std::strtoull(argv[2], &end, 10) : 0x5eed1234abcdULL;
    if (argc > 2 && (end == argv[2] || *end != '\0')) {
        std::fprintf(stderr, "dxl_status_fuzz: seed must be an unsigned integer, got '%s'\n", argv[2]);
        return 2;
    }
    if (argc > 3 && std::strcmp(argv[3], "random") != 0 && std::strcmp(argv[3], "forge") != 0) {
        std::fprintf(stderr, "dxl_status_fuzz: third argument must be 'random' or 'forge', got '%s'\n", argv[3]);
        return 2;
    }
    constexpr size_t kMaxTotal = sizeof g_stream - 512;
    if (total_arg == 0 || total_arg > kMaxTotal) {
        std::fprintf(stderr, "dxl_status_fuzz: byte count %llu outside 1..%zu (the stream buffer is static)\n",
                     total_arg, kMaxTotal);
        return 2;
    }
    const size_t total = static_cast<size_t>(total_arg);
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
            if (n_expected >= kMaxExpected) {
                std::fprintf(stderr, "dxl_status_fuzz: more than %zu valid packets; ask for fewer bytes\n", kMaxExpected);
                return 2;
            }
            Expected &e = g_expected[n_expected++];
            e.start = len;
            e.end = len + n - 1;
            e.id = id;
            e.error = params[0];
            e.n = np;
            std::memcpy(e.params, params + 1, np);
        }
        std::memcpy(g_stream + len, pkt, n);
        len += n;
    }

    StatusParser parser;
    size_t got = 0, wrong = 0, next = 0, chance = 0, shadowed = 0;
    // a frame ending at stream[k] that the stream really holds: header FF FF FD 00,
    // length field, CRC over the rest matching its last two bytes; its start or SIZE_MAX
    auto chance_start = [&](size_t k) -> size_t {
        for (size_t s0 = k >= kMaxPacket ? k - kMaxPacket : 0; s0 + 9 <= k; ++s0) {
            const uint8_t *h = g_stream + s0;
            if (h[0] != 0xFF || h[1] != 0xFF || h[2] != 0xFD || h[3] != 0x00) continue;
            const size_t wire = 7u + (h[5] | (h[6] << 8));
            if (s0 + wire - 1 != k) continue;
            if (crc_bitwise(h, wire - 2) == static_cast<uint16_t>(g_stream[k - 1] | (g_stream[k] << 8))) return s0;
        }
        return SIZE_MAX;
    };
    auto check = [&](const StatusPacket &p, size_t k) {
        // An independent look at what came out: rebuild it and check the CRC bitwise.
        uint8_t body[kMaxPacket];
        body[0] = p.error;
        std::memcpy(body + 1, p.params, p.n_params);
        uint8_t re[kMaxPacket];
        const size_t rn = build_packet(re, sizeof re, p.id, kStatus, body, p.n_params + 1u);
        const bool crc_ok = rn > 0 && crc_bitwise(re, rn - 2) == static_cast<uint16_t>(re[rn - 2] | (re[rn - 1] << 8));
        const Expected *e = next < n_expected ? &g_expected[next] : nullptr;
        const bool match = e && crc_ok && e->end == k && e->id == p.id && e->error == p.error && e->n == p.n_params &&
                           std::memcmp(e->params, p.params, p.n_params) == 0;
        ++got;
        if (match) {
            ++next;
            return;
        }
        const size_t s0 = crc_ok ? chance_start(k) : SIZE_MAX;
        bool ok = s0 != SIZE_MAX && g_stream[s0 + 4] == p.id;
        if (ok) {
            // what the chance frame overlapped is gone with it; anything that ended
            // before it started should have come out already
            while (next < n_expected && g_expected[next].start <= k) {
                if (g_expected[next].end < s0) ok = false;
                ++next;
                ++shadowed;
            }
        }
        if (ok) {
            ++chance;
            return;
        }
        if (wrong < 5) std::printf("unexpected packet #%zu: id %u err %u n %u at byte %zu\n", got - 1, p.id, p.error,
                                   p.n_params, k);
        ++wrong;
    };
    for (size_t k = 0; k < len; ++k) {
        parser.push(g_stream[k]);
        while (parser.poll()) check(parser.packet(), k);
    }
    while (parser.poll()) check(parser.packet(), len - 1);
    if (argc > 3 && std::strcmp(argv[3], "forge") == 0) {
        // the checker's own test: a packet the stream does not hold must count as wrong
        StatusPacket fake{};
        fake.id = 7;
        fake.n_params = 3;
        check(fake, len / 2);
    }
    const size_t delivered_valid = got - chance - wrong;

    const ParserStats &s = parser.stats();
    std::printf("bytes %zu valid %zu corrupted %zu garbage %zu delivered %zu delivered_valid %zu chance %zu shadowed %zu "
                "wrong %zu crc_errors %u bad_frames %u skipped %u\n",
                len, n_expected, n_corrupt, n_garbage_bytes, got, delivered_valid, chance, shadowed, wrong, s.crc_errors,
                s.bad_frames, s.bytes_skipped);
    if (wrong != 0 || next != n_expected || delivered_valid + shadowed != n_expected) {
        std::printf("FAIL\n");
        return 1;
    }
    std::printf("PASS\n");
    return 0;
}
