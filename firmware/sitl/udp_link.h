// udp_link.h — SITL: a MAVLink link on a UDP socket (host-only, POSIX).
//
// Listens on a port (loopback unless another address is given) and sends to every
// address that sent to it within kPeerTimeoutUs, up to kPeersMax at once (several
// ground stations: QGroundControl, MAVProxy, pymavlink connect unchanged), plus a
// fixed peer given up front. With
// baud > 0 it models the APC220 radio's UART: writes go into a transmit FIFO of
// fifo_bytes that drains at baud/10 bytes/s of simulated time (8N1); each frame
// leaves as one datagram when its last byte has gone out, and is optionally logged
// as a tlog record (8-byte big-endian time in us + frame) stamped with that time.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <cstdio>

#include "comm/byte_link.h"

namespace ah::sitl {

class UdpLink final : public ah::comm::ByteLink {
public:
    static constexpr size_t kFifoMax = 4096;
    static constexpr int kFramesMax = 256;

    static constexpr int kPeersMax = 8;
    static constexpr uint64_t kPeerTimeoutUs = 10000000;  // a ground station silent this long is dropped

    // bind_addr: IPv4 address to listen on (nullptr: 127.0.0.1)
    bool open(uint16_t port, uint32_t baud, size_t fifo_bytes, const char *bind_addr = nullptr);
    bool set_peer(const char *host, uint16_t port);
    void set_tlog(FILE *f) { tlog_ = f; }

    size_t read(uint8_t *buf, size_t n) override;
    size_t write(const uint8_t *buf, size_t n) override;
    size_t tx_space() const override;

    // Advance the UART model to now_us (simulated) and send what has left the wire.
    void drain(uint64_t now_us);

    uint64_t wire_bytes() const { return wire_bytes_; }
    uint32_t overflows() const { return overflows_; }
    size_t max_fill() const { return max_fill_; }
    uint64_t datagrams_in() const { return datagrams_in_; }

private:
    void send_now(const uint8_t *buf, size_t n, uint64_t t_us);

    int fd_ = -1;
    uint32_t baud_ = 0;
    size_t fifo_cap_ = 0;
    struct Peer {
        sockaddr_in addr;
        uint64_t last_us;
        bool fixed;
    };
    void heard(const sockaddr_in &from);
    Peer peers_[kPeersMax] = {};
    int n_peers_ = 0;
    // receive: one datagram at a time
    uint8_t rx_[2048];
    size_t rx_len_ = 0, rx_pos_ = 0;
    // transmit FIFO (radio model): bytes plus the length of each queued frame
    uint8_t fifo_[kFifoMax];
    size_t fifo_len_ = 0;
    size_t frame_len_[kFramesMax];
    int frames_ = 0;
    double wire_credit_ = 0;   // bytes the wire may still carry in the current step
    size_t head_sent_ = 0;     // bytes of the first frame already on the wire
    uint64_t last_us_ = 0;
    uint64_t now_us_ = 0;
    bool started_ = false;
    uint64_t wire_bytes_ = 0;
    uint32_t overflows_ = 0;
    size_t max_fill_ = 0;
    uint64_t datagrams_in_ = 0;
    FILE *tlog_ = nullptr;
};

}  // namespace ah::sitl
