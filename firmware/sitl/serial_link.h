// serial_link.h — SITL: a MAVLink link on a serial device (host-only, POSIX).
//
// The second ByteLink of the SITL next to UdpLink: a tty (USB CDC-ACM, a USB-serial
// adapter) or one end of a pty pair, so the HIL bridge exercises the real serial
// code path (termios, a byte stream with no datagram boundaries, partial writes).
// The device is opened raw (8N1, no echo, no line editing, no flow control) and
// non-blocking. The kernel's transmit queue can refuse bytes at any time, so writes
// go through a fixed ring: tx_space() is what the ring still takes, and the ring is
// pushed to the device on every write(), read() and drain() (no heap, no blocking).
// No peer (pty slave not open, USB unplugged: EIO/hang-up) shows in peer_lost(),
// cleared by the next byte that goes through; meanwhile queued bytes are dropped
// (nobody would read them) and the link reads nothing.
#pragma once

#include <cstddef>
#include <cstdint>

#include "comm/byte_link.h"

namespace ah::sitl {

class SerialLink final : public ah::comm::ByteLink {
public:
    static constexpr size_t kTxRing = 16384;

    // spec: a device path (/dev/ttyACM0, /dev/pts/N) or "fd:N", an inherited open
    // descriptor (the master of a pty pair the parent made with openpty()).
    // baud only matters on a real UART (a pty or USB CDC ignores it). false: cannot open.
    bool open(const char *spec, uint32_t baud);

    size_t read(uint8_t *buf, size_t n) override;
    size_t write(const uint8_t *buf, size_t n) override;
    size_t tx_space() const override { return kTxRing - tx_len_; }

    // Push queued bytes to the device (call once per loop pass).
    void drain();

    bool peer_lost() const { return lost_; }
    uint64_t wire_bytes() const { return wire_bytes_; }
    uint64_t rx_bytes() const { return rx_bytes_; }

private:
    void flush();

    int fd_ = -1;
    bool lost_ = false;
    uint8_t tx_[kTxRing];
    size_t tx_head_ = 0, tx_len_ = 0;  // ring: first queued byte, bytes queued
    uint64_t wire_bytes_ = 0;
    uint64_t rx_bytes_ = 0;
};

}  // namespace ah::sitl
