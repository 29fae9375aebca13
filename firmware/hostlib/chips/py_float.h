// py_float.h — Python's float semantics where the barometer models need them (pow and
// round with their errors, a 24-bit clip), so a chip refuses a transfer exactly where the
// Python arithmetic of its datasheet compensation would raise. Host-only C++.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>

namespace ah::sim::pyfloat {

// ------------------------------------------------------------------ Python float semantics
// float ** float as CPython's float_pow computes it: its special cases, then libm pow on the
// magnitude, and OverflowError (false here) for an infinite result of finite operands or
// an ERANGE underflow that did not reach zero. The exponent goes through a volatile so the
// compiler cannot fold pow(x, 2.0) into x * x (which can differ in the last bit).
inline bool py_pow(double x, double y, double &out)
{
    if (y == 0.0) {
        out = 1.0;
        return true;
    }
    if (std::isnan(x) || std::isinf(x)) {  // (only integer exponents 2, 3 are used here)
        const bool odd = std::fmod(y, 2.0) != 0.0;
        out = std::isnan(x) ? x : odd ? x : std::fabs(x);
        return true;
    }
    if (x == 0.0) {
        out = std::fmod(y, 2.0) != 0.0 ? x : 0.0;
        return true;
    }
    bool negate = false;
    if (x < 0.0) {
        x = -x;
        negate = std::fmod(y, 2.0) != 0.0;
    }
    if (x == 1.0) {
        out = negate ? -1.0 : 1.0;
        return true;
    }
    volatile double e = y;
    errno = 0;
    double r = std::pow(x, e);
    int err = errno;
    if (err == 0 && std::isinf(r)) err = ERANGE;
    else if (err == ERANGE && r == 0.0) err = 0;
    if (negate) r = -r;
    out = r;
    return err == 0;
}

// round(x) of a float: half to even (nearbyint in the default mode); ValueError /
// OverflowError for nan / inf
inline bool py_round(double x, double &out)
{
    if (!std::isfinite(x)) return false;
    out = std::nearbyint(x);
    return true;
}

constexpr double kTwo42 = 4398046511104.0;  // 2^42: |u| below it has an exact cube in __int128
// the largest double whose integer cube Python still converts to a (finite) float; the
// integers next to it behave alike (checked with exact integers when this was derived)
constexpr double kCubeMax = 0x1.428a2f98d728ap+341;

// bmp388._clip24 of an integer-valued double
inline int32_t clip24(double v) { return v < 0.0 ? 0 : v > 16777215.0 ? 0xFFFFFF : static_cast<int32_t>(v); }


}  // namespace ah::sim::pyfloat
