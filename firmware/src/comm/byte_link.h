// byte_link.h — a byte-stream link (UART, USB serial, UDP in SITL) as the MAVLink
// layer sees it. Implementations never block: read() returns what has arrived,
// write() takes at most tx_space() bytes (a frame that does not fit is refused
// whole by the caller, so nothing is ever cut in half or silently dropped).
#pragma once

#include <cstddef>
#include <cstdint>

namespace ah::comm {

class ByteLink {
public:
    // Copy up to n received bytes into buf; returns how many (0 when none waiting).
    virtual size_t read(uint8_t *buf, size_t n) = 0;
    // Queue n bytes for transmission; returns the count taken (== n when n <= tx_space()).
    virtual size_t write(const uint8_t *buf, size_t n) = 0;
    // Bytes write() accepts right now without overflowing the transmit buffer.
    virtual size_t tx_space() const = 0;
    // The line rate of a serial link (radio, companion UART): set_baud() reopens the
    // port at that rate and returns false when the link has no line rate (USB, a
    // socket) or the UART cannot generate it; baud() is 0 for such links.
    virtual bool set_baud(uint32_t baud) { (void)baud; return false; }
    virtual uint32_t baud() const { return 0; }

protected:
    ~ByteLink() = default;  // links live for the whole run and are never deleted through this
};

}  // namespace ah::comm
