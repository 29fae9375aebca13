// udp_link.cpp — see udp_link.h.
#include "udp_link.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>

namespace ah::sitl {

bool UdpLink::open(uint16_t port, uint32_t baud, size_t fifo_bytes, const char *bind_addr)
{
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    if (fd_ < 0) return false;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    if (::inet_pton(AF_INET, bind_addr != nullptr ? bind_addr : "127.0.0.1", &a.sin_addr) != 1) return false;
    a.sin_port = htons(port);
    if (::bind(fd_, reinterpret_cast<sockaddr *>(&a), sizeof a) != 0) return false;
    ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL, 0) | O_NONBLOCK);
    baud_ = baud;
    fifo_cap_ = fifo_bytes < kFifoMax ? fifo_bytes : kFifoMax;
    return true;
}

bool UdpLink::set_peer(const char *host, uint16_t port)
{
    sockaddr_in p{};
    p.sin_family = AF_INET;
    p.sin_port = htons(port);
    if (::inet_pton(AF_INET, host, &p.sin_addr) != 1 || n_peers_ >= kPeersMax) return false;
    peers_[n_peers_++] = Peer{p, 0, true};
    return true;
}

void UdpLink::heard(const sockaddr_in &from)
{
    int oldest = -1;
    for (int k = 0; k < n_peers_; ++k) {
        Peer &p = peers_[k];
        if (p.addr.sin_addr.s_addr == from.sin_addr.s_addr && p.addr.sin_port == from.sin_port) {
            p.last_us = now_us_;
            return;
        }
        if (!p.fixed && (oldest < 0 || p.last_us < peers_[oldest].last_us)) oldest = k;
    }
    if (n_peers_ < kPeersMax) {
        peers_[n_peers_++] = Peer{from, now_us_, false};
    } else if (oldest >= 0) {
        peers_[oldest] = Peer{from, now_us_, false};  // the longest silent one makes room
    }
}

size_t UdpLink::read(uint8_t *buf, size_t n)
{
    if (rx_pos_ >= rx_len_) {
        sockaddr_in from{};
        socklen_t fl = sizeof from;
        const ssize_t r = ::recvfrom(fd_, rx_, sizeof rx_, 0, reinterpret_cast<sockaddr *>(&from), &fl);
        if (r <= 0) return 0;
        rx_len_ = static_cast<size_t>(r);
        rx_pos_ = 0;
        heard(from);  // a ground station: it gets everything from now on
        ++datagrams_in_;
    }
    const size_t k = (rx_len_ - rx_pos_) < n ? (rx_len_ - rx_pos_) : n;
    std::memcpy(buf, rx_ + rx_pos_, k);
    rx_pos_ += k;
    return k;
}

size_t UdpLink::tx_space() const
{
    if (baud_ == 0) return 65535;  // a USB-like link: the host takes everything
    if (frames_ >= kFramesMax) return 0;
    return fifo_cap_ - fifo_len_;
}

void UdpLink::send_now(const uint8_t *buf, size_t n, uint64_t t_us)
{
    wire_bytes_ += n;
    if (tlog_ != nullptr) {
        uint8_t ts[8];
        for (int k = 0; k < 8; ++k) ts[k] = static_cast<uint8_t>(t_us >> (56 - 8 * k));
        std::fwrite(ts, 1, 8, tlog_);
        std::fwrite(buf, 1, n, tlog_);
    }
    int keep = 0;
    for (int k = 0; k < n_peers_; ++k) {
        const Peer &p = peers_[k];
        if (!p.fixed && now_us_ > p.last_us + kPeerTimeoutUs) continue;  // gone quiet: dropped
        (void)::sendto(fd_, buf, n, 0, reinterpret_cast<const sockaddr *>(&p.addr), sizeof p.addr);
        peers_[keep++] = p;
    }
    n_peers_ = keep;
}

size_t UdpLink::write(const uint8_t *buf, size_t n)
{
    if (baud_ == 0) {
        send_now(buf, n, now_us_);
        return n;
    }
    if (n > tx_space()) {  // a real UART driver would drop or block: count it
        ++overflows_;
        return 0;
    }
    std::memcpy(fifo_ + fifo_len_, buf, n);
    fifo_len_ += n;
    frame_len_[frames_++] = n;
    if (fifo_len_ > max_fill_) max_fill_ = fifo_len_;
    return n;
}

void UdpLink::drain(uint64_t now_us)
{
    if (!started_) {
        started_ = true;
        last_us_ = now_us;
    }
    const uint64_t dt = now_us - last_us_;
    last_us_ = now_us_ = now_us;
    if (baud_ == 0) return;
    wire_credit_ += static_cast<double>(dt) * 1e-6 * (baud_ / 10.0);
    if (fifo_len_ == 0) {
        wire_credit_ = 0;  // an idle wire does not save up capacity
        return;
    }
    while (frames_ > 0 && wire_credit_ >= 1.0) {
        const size_t left = frame_len_[0] - head_sent_;
        const size_t can = static_cast<size_t>(wire_credit_);
        if (can < left) {
            head_sent_ += can;
            wire_credit_ -= static_cast<double>(can);
            break;
        }
        wire_credit_ -= static_cast<double>(left);
        const size_t len = frame_len_[0];
        send_now(fifo_, len, now_us);
        std::memmove(fifo_, fifo_ + len, fifo_len_ - len);
        fifo_len_ -= len;
        std::memmove(frame_len_, frame_len_ + 1, sizeof(size_t) * static_cast<size_t>(frames_ - 1));
        --frames_;
        head_sent_ = 0;
    }
    if (fifo_len_ == 0) wire_credit_ = 0;
}

}  // namespace ah::sitl
