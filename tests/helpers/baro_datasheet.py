"""The barometers' compensation written out from their datasheets, independently of the chip
models and the firmware drivers: BMP180 datasheet 3.5 (integer, figure 4) with its worked
example, and the BMP3 API's floating-point formulas (compensate_temperature /
compensate_pressure) with the BMP388 calibration test vector."""
from __future__ import annotations

import struct

# BMP180 datasheet 3.5: the example's calibration (AC1..MD), raw values and results
BMP180_EXAMPLE = dict(ac1=408, ac2=-72, ac3=-14383, ac4=32741, ac5=32757, ac6=23153, b1=6190, b2=4, mb=-32768,
                      mc=-8711, md=2868)
BMP180_UT, BMP180_UP, BMP180_T, BMP180_P = 27898, 23843, 150, 69964
# BMP388: calibration NVM 0x31..0x45 of the test vector, its data registers 0x04..0x09, T [degC], P [Pa]
BMP388_NVM = bytes.fromhex("236B5849F65CFFCEF42300EA636E79F3F6AA4312C4")
BMP388_UP, BMP388_UT = 7184279, 8771699
BMP388_T, BMP388_P = 30.499314453874284, 100876.00634692


def bmp180_compensate(c: dict, ut: int, up: int, oss: int) -> tuple[int, int]:
    """BMP180 datasheet 3.5 figure 4, integer arithmetic ('/' truncating, as the datasheet's C)."""
    def div(a: int, b: int) -> int:
        q = abs(a) // abs(b)
        return q if (a >= 0) == (b > 0) else -q
    x1 = (ut - c["ac6"]) * c["ac5"] >> 15
    x2 = div(c["mc"] << 11, x1 + c["md"])
    b5 = x1 + x2
    t = (b5 + 8) >> 4
    b6 = b5 - 4000
    x1 = (c["b2"] * (b6 * b6 >> 12)) >> 11
    x2 = c["ac2"] * b6 >> 11
    b3 = div(((c["ac1"] * 4 + x1 + x2) << oss) + 2, 4)
    x1 = c["ac3"] * b6 >> 13
    x2 = (c["b1"] * (b6 * b6 >> 12)) >> 16
    x3 = (x1 + x2 + 2) >> 2
    b4 = c["ac4"] * ((x3 + 32768) & 0xFFFFFFFF) >> 15
    b7 = ((up - b3) & 0xFFFFFFFF) * (50000 >> oss)
    p = (b7 * 2) // b4 if b7 < 0x80000000 else (b7 // b4) * 2
    x1 = (p >> 8) * (p >> 8)
    x1 = (x1 * 3038) >> 16
    x2 = (-7357 * p) >> 16
    return t, p + ((x1 + x2 + 3791) >> 4)


def bmp388_compensate(nvm: bytes, ut: int, up: int) -> tuple[float, float]:
    """BMP3 API parse_calib_data + compensate_temperature / compensate_pressure (double)."""
    t1, t2, t3, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11 = struct.unpack("<HHbhhbbHHbbhbb", nvm)
    T1, T2, T3 = t1 * 2.0 ** 8, t2 / 2.0 ** 30, t3 / 2.0 ** 48
    P1, P2 = (p1 - 2 ** 14) / 2.0 ** 20, (p2 - 2 ** 14) / 2.0 ** 29
    P3, P4, P5, P6 = p3 / 2.0 ** 32, p4 / 2.0 ** 37, p5 * 2.0 ** 3, p6 / 2.0 ** 6
    P7, P8, P9, P10, P11 = p7 / 2.0 ** 8, p8 / 2.0 ** 15, p9 / 2.0 ** 48, p10 / 2.0 ** 48, p11 / 2.0 ** 65
    d1 = ut - T1
    t = d1 * T2 + d1 * d1 * T3
    out1 = P5 + P6 * t + P7 * t * t + P8 * t ** 3
    out2 = up * (P1 + P2 * t + P3 * t * t + P4 * t ** 3)
    out3 = up * up * (P9 + P10 * t) + up ** 3 * P11
    return t, out1 + out2 + out3
