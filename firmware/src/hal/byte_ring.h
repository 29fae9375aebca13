// byte_ring.h — single-producer / single-consumer byte FIFO with fixed storage.
//
// Used by the UART HALs (host and target) so that reads and writes never block and
// never allocate. N must be a power of two: indices run freely and wrap, so the fill
// level is a plain unsigned subtraction and full/empty need no extra flag.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace ah::hal {

template <size_t N>
class ByteRing {
    static_assert(N >= 2 && (N & (N - 1)) == 0, "ByteRing size must be a power of two");

public:
    size_t size() const { return static_cast<size_t>(head_ - tail_); }
    size_t space() const { return N - size(); }
    bool empty() const { return head_ == tail_; }
    void clear() { tail_ = head_; }

    bool push(uint8_t b)
    {
        if (size() >= N) return false;
        buf_[head_ & (N - 1)] = b;
        ++head_;
        return true;
    }
    bool pop(uint8_t *b)
    {
        if (empty()) return false;
        *b = buf_[tail_ & (N - 1)];
        ++tail_;
        return true;
    }
    // Copies as many bytes as fit; returns how many were queued (never blocks). At most
    // two memcpy (the free space wraps at most once); the index moves after the data.
    size_t write(const uint8_t *data, size_t n)
    {
        const size_t k = n < space() ? n : space();
        const size_t at = head_ & (N - 1), first = k < N - at ? k : N - at;
        std::memcpy(&buf_[at], data, first);
        std::memcpy(buf_, data + first, k - first);
        head_ += static_cast<uint32_t>(k);
        return k;
    }
    size_t read(uint8_t *out, size_t n)
    {
        const size_t k = n < size() ? n : size();
        const size_t at = tail_ & (N - 1), first = k < N - at ? k : N - at;
        std::memcpy(out, &buf_[at], first);
        std::memcpy(out + first, buf_, k - first);
        tail_ += static_cast<uint32_t>(k);
        return k;
    }

private:
    uint8_t buf_[N] = {};
    uint32_t head_ = 0;  // next write index (free-running)
    uint32_t tail_ = 0;  // next read index (free-running)
};

}  // namespace ah::hal
