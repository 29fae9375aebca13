// dxl_protocol.h — DYNAMIXEL Protocol 2.0 framing: CRC-16, instruction packets with
// byte stuffing, and a streaming status-packet parser that resynchronises on the
// next header after garbage (ROBOTIS e-manual, Protocol 2.0: packet, instructions, CRC, byte stuffing).
//
// Pure functions and one parser object; no I/O, no heap. The transaction layer
// (dxl_bus.h) and the XH430 chain driver (xh430_chain.h) sit on top.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ah::dxl {

constexpr uint8_t kBroadcastId = 0xFE;
constexpr uint8_t kMaxId = 0xFC;  // 252; 0xFD and 0xFF are not IDs

enum Instruction : uint8_t {
    kPing = 0x01,
    kRead = 0x02,
    kWrite = 0x03,
    kRegWrite = 0x04,
    kAction = 0x05,
    kFactoryReset = 0x06,
    kReboot = 0x08,
    kClear = 0x10,
    kStatus = 0x55,
    kSyncRead = 0x82,
    kSyncWrite = 0x83,
    kFastSyncRead = 0x8A,
    kBulkRead = 0x92,
    kBulkWrite = 0x93,
};

// Error byte of a status packet: bit 7 = alert (read Hardware Error Status, addr 70),
// bits 6:0 = error number.
constexpr uint8_t kErrAlert = 0x80;
enum ErrorNumber : uint8_t {
    kErrNone = 0,
    kErrResultFail = 1,
    kErrInstruction = 2,
    kErrCrc = 3,
    kErrDataRange = 4,
    kErrDataLength = 5,
    kErrDataLimit = 6,
    kErrAccess = 7,
};

// Largest packet (on the wire, after stuffing) the firmware builds or accepts. The
// 200 Hz cycle needs ~32 bytes per status packet; 192 leaves room for PING/READ of
// whole control-table blocks while keeping the parser's rescans short.
constexpr size_t kMaxPacket = 192;
constexpr size_t kHeaderLen = 7;  // FF FF FD 00 ID LEN_L LEN_H
constexpr size_t kMaxStatusParams = kMaxPacket - kHeaderLen - 4;  // minus 0x55, ERR, CRC

// CRC-16/UMTS (poly 0x8005, init 0, MSB first, no reflection, no final XOR), the
// table-driven update of ROBOTIS's update_crc (ROBOTIS e-manual, Protocol 2.0 CRC).
uint16_t crc16(uint16_t crc, const uint8_t *data, size_t n);

// Builds FF FF FD 00 | id | LEN | inst | params (stuffed) | CRC into out. Returns the
// number of bytes, or 0 if it does not fit in cap (or kMaxPacket).
size_t build_packet(uint8_t *out, size_t cap, uint8_t id, uint8_t inst, const uint8_t *params, size_t n_params);

// Convenience builders for the instructions the master uses (little-endian fields).
size_t build_ping(uint8_t *out, size_t cap, uint8_t id);
size_t build_read(uint8_t *out, size_t cap, uint8_t id, uint16_t addr, uint16_t len);
size_t build_write(uint8_t *out, size_t cap, uint8_t id, uint16_t addr, const uint8_t *data, uint16_t len);
// ids[n]: the servos that answer, in that order.
size_t build_sync_read(uint8_t *out, size_t cap, uint16_t addr, uint16_t len, const uint8_t *ids, size_t n);
// data: n blocks of len bytes, block k for ids[k].
size_t build_sync_write(uint8_t *out, size_t cap, uint16_t addr, uint16_t len, const uint8_t *ids,
                        const uint8_t *data, size_t n);

struct StatusPacket {
    uint8_t id = 0;
    uint8_t error = 0;
    uint16_t n_params = 0;  // after removing the stuffing
    uint8_t params[kMaxStatusParams] = {};
};

struct ParserStats {
    uint32_t packets = 0;       // good status packets delivered
    uint32_t crc_errors = 0;    // framed packets whose CRC did not match (dropped)
    uint32_t bad_frames = 0;    // header found but reserved/ID/length/instruction invalid
    uint32_t bytes_skipped = 0; // bytes discarded while hunting for a header
};

// Streaming parser for status packets. Usage, per received byte:
//     parser.push(b); while (parser.poll()) use(parser.packet());
// poll() returns true at most once per packet; bytes after it stay buffered, so
// keep calling until it returns false. A candidate that fails validation (bad CRC,
// bad length, ...) is dropped one byte at a time and the rest rescanned, and a
// complete valid packet behind a still-incomplete false header is delivered at once,
// so a real packet that garbage had swallowed is still found, without delay.
class StatusParser {
public:
    // Rejects length fields that would hold more than max_params parameters (the
    // master sets the largest reply it expects, so a corrupted length cannot hold the
    // parser waiting for bytes that never come).
    void set_max_params(size_t max_params);
    void reset();
    void push(uint8_t b);
    bool poll();
    const StatusPacket &packet() const { return pkt_; }
    const ParserStats &stats() const { return stats_; }

private:
    void drop_front();
    size_t candidate_total(size_t at) const;
    bool take_inner_packet();
    // the front changed: the candidate there is judged again, later headers searched again
    void forget_inner() { inner_scan_ = 1; n_inner_ = 0; front_total_ = 0; }
    bool validate_and_take(size_t at, size_t total);

    static constexpr size_t kMaxInner = 4;
    static_assert(kMaxPacket <= 256, "inner_ holds byte offsets");

    uint8_t buf_[kMaxPacket] = {};
    size_t len_ = 0;
    size_t inner_scan_ = 1;        // next offset to search for a later header
    uint8_t inner_[kMaxInner] = {};  // later header starts seen behind an incomplete candidate
    size_t n_inner_ = 0;
    // candidate_total(0) of the incomplete candidate at buf_[0] (0: not judged yet): only
    // bytes behind it arrive until something is consumed, so it holds until forget_inner
    size_t front_total_ = 0;
    size_t max_params_ = kMaxStatusParams;
    StatusPacket pkt_;
    ParserStats stats_;
};

}  // namespace ah::dxl
