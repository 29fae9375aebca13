// text.cpp — see text.h. Numbers: sign, integer part, fixed decimals; non-finite
// values print as "nan"/"inf"; everything is cut at 50 characters.
#include "mavlink/text.h"

#include <cmath>

namespace ah::mav {

TextBuf &TextBuf::add(const char *s)
{
    return add_n(s, kCap);
}

TextBuf &TextBuf::add_n(const char *s, size_t max_n)
{
    for (size_t k = 0; k < max_n && s[k] != '\0' && n_ < kCap; ++k) buf_[n_++] = s[k];
    buf_[n_] = '\0';
    return *this;
}

TextBuf &TextBuf::add_num(double v, int decimals)
{
    if (std::isnan(v)) return add("nan");
    if (std::isinf(v)) return add(v < 0 ? "-inf" : "inf");
    if (v < 0) {
        add("-");
        v = -v;
    }
    if (decimals < 0) decimals = 0;
    if (decimals > 6) decimals = 6;
    double scale = 1;
    for (int k = 0; k < decimals; ++k) scale *= 10;
    if (v * scale > 1.8e19) return add("big");
    unsigned long long whole = static_cast<unsigned long long>(std::llround(v * scale));
    char digits[24];
    int nd = 0;
    do {
        digits[nd++] = static_cast<char>('0' + whole % 10);
        whole /= 10;
    } while (whole != 0 || nd <= decimals);
    char out[28];
    int o = 0;
    for (int k = nd - 1; k >= 0; --k) {
        out[o++] = digits[k];
        if (k == decimals && decimals > 0) out[o++] = '.';
    }
    out[o] = '\0';
    return add(out);
}

}  // namespace ah::mav
