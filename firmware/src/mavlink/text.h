// text.h — bounded text building for STATUSTEXT (no stdio on the target).
#pragma once

#include <cstddef>

namespace ah::mav {

class TextBuf {
public:
    static constexpr size_t kCap = 50;  // STATUSTEXT.text is char[50]
    TextBuf &add(const char *s);
    TextBuf &add_n(const char *s, size_t max_n);  // at most max_n chars of s (param ids)
    TextBuf &add_num(double v, int decimals);
    const char *c_str() const { return buf_; }

private:
    char buf_[kCap + 1] = {};
    size_t n_ = 0;
};

}  // namespace ah::mav
