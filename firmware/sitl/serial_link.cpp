// serial_link.cpp — see serial_link.h.
#include "serial_link.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

namespace ah::sitl {
namespace {

speed_t speed_of(uint32_t baud)
{
    switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    default: return B0;  // keep the device's rate
    }
}

}  // namespace

bool SerialLink::open(const char *spec, uint32_t baud)
{
    if (spec == nullptr) return false;
    if (std::strncmp(spec, "fd:", 3) == 0) {
        char *end = nullptr;
        const long fd = std::strtol(spec + 3, &end, 10);
        if (end == spec + 3 || *end != '\0' || fd < 0 || ::fcntl(static_cast<int>(fd), F_GETFD) < 0) return false;
        fd_ = static_cast<int>(fd);
    } else {
        fd_ = ::open(spec, O_RDWR | O_NOCTTY | O_NONBLOCK);
        if (fd_ < 0) return false;
    }
    ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL, 0) | O_NONBLOCK);
    ::fcntl(fd_, F_SETFD, FD_CLOEXEC);
    termios t;
    if (::tcgetattr(fd_, &t) == 0) {  // not a tty (a pipe, a socket): bytes pass as they are
        ::cfmakeraw(&t);              // 8N1 raw: no echo, no CR/LF mapping, no signals
        t.c_cflag |= CLOCAL | CREAD;
        t.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS);
        t.c_cc[VMIN] = 0;
        t.c_cc[VTIME] = 0;
        const speed_t s = speed_of(baud);
        if (s != B0) {
            ::cfsetispeed(&t, s);
            ::cfsetospeed(&t, s);
        }
        ::tcsetattr(fd_, TCSANOW, &t);
    }
    return true;
}

void SerialLink::flush()
{
    while (tx_len_ > 0) {
        const size_t run = (tx_head_ + tx_len_ <= kTxRing) ? tx_len_ : kTxRing - tx_head_;
        const ssize_t w = ::write(fd_, tx_ + tx_head_, run);
        if (w > 0) {
            tx_head_ = (tx_head_ + static_cast<size_t>(w)) % kTxRing;
            tx_len_ -= static_cast<size_t>(w);
            wire_bytes_ += static_cast<uint64_t>(w);
            lost_ = false;
            continue;
        }
        if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;  // kernel queue full
        lost_ = true;  // EIO: no one at the other end; what is queued would never be read
        tx_len_ = 0;
    }
    if (tx_len_ == 0) tx_head_ = 0;
}

size_t SerialLink::read(uint8_t *buf, size_t n)
{
    if (fd_ < 0) return 0;
    flush();
    const ssize_t r = ::read(fd_, buf, n);
    if (r > 0) {
        rx_bytes_ += static_cast<uint64_t>(r);
        lost_ = false;
        return static_cast<size_t>(r);
    }
    // 0 on a tty in raw mode with VMIN 0 means "nothing yet"; EIO means hang-up
    if (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) lost_ = true;
    return 0;
}

size_t SerialLink::write(const uint8_t *buf, size_t n)
{
    if (fd_ < 0) return 0;
    if (n > tx_space()) return 0;
    for (size_t k = 0; k < n; ++k) tx_[(tx_head_ + tx_len_ + k) % kTxRing] = buf[k];
    tx_len_ += n;
    flush();
    return n;
}

void SerialLink::drain()
{
    if (fd_ >= 0) flush();
}

}  // namespace ah::sitl
