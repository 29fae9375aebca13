// udp_link.h — SITL: a MAVLink link on a UDP socket (host-only, POSIX).
//
// Listens on a port of one local address (loopback unless told otherwise: a SITL is
// nobody's business beyond this machine) and sends every frame to every peer that
// has sent it a datagram, up to kPeersMax (the newest replaces the one heard from
// longest ago), as the radio's broadcast reaches every ground station in range;
// QGroundControl, MAVProxy and pymavlink connect unchanged. A fixed peer given up
// front is served from the start and never replaced. With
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

    // listen_addr: a dotted IPv4 address ("127.0.0.1", "0.0.0.0" for every interface)
    bool open(const char *listen_addr, uint16_t port, uint32_t baud, size_t fifo_bytes);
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
    int peers() const { return n_peers_; }

private:
    void send_now(const uint8_t *buf, size_t n, uint64_t t_us);
    void heard(const sockaddr_in &from);

    int fd_ = -1;
    uint32_t baud_ = 0;
    size_t fifo_cap_ = 0;
    struct Peer {
        sockaddr_in addr;
        uint64_t heard;  // datagram count when last heard (age order)
        bool fixed;      // given up front (--out): never replaced
    };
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
