/* sim_fast_baro.h — extern "C" surface of the C++ BMP388 and BMP180 register models
 * (sim_fast_baro.cpp), the SITL's fast path for the two barometers. Python reads this
 * header itself (aerohook.fwlib.header_cdef("sim_fast_baro.h")): keep it plain C. */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* which chip the per-chip calls mean */
enum { AH_FAST_BMP388 = 0, AH_FAST_BMP180 = 1 };

/* Both chips to power-on state with the default truth (101325 Pa,
 * 20 degC), answering Wire (port 0) at these 7-bit addresses; 0xFF (or anything above
 * 0x7F, or the other chip's address for the BMP180) leaves that chip off the bus.
 * The IMU/magnetometer fast chips are asked first; ah_sim_i2c_set_callback turns
 * these off again. */
void ah_fast_baros_enable(uint8_t bmp388_addr, uint8_t bmp180_addr);
void ah_fast_baros_disable(void);

/* The SITL's per-update call: the same pressure [Pa] and temperature [degC] into both
 * chips. -1 and nothing changed when a value is not finite. */
int ah_fast_baros_set_truth(double pressure_pa, double temp_c);

/* For tests: the truth of one chip (-1 and nothing changed when not finite or which
 * is unknown) and read back into out[0] = pressure_pa, out[1] = temp_c. */
int ah_fast_baro_set_truth(int which, double pressure_pa, double temp_c);
int ah_fast_baro_truth(int which, double *out);

/* One transfer straight to a chip, as the bus would do it: 0 ok, 2 when the chip refuses
 * (truth its compensation cannot invert; the transfer stops there), -1 bad arguments. */
int ah_fast_baro_transfer(int which, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx,
                          uint16_t nrx);

/* One chip back to power-on with default truth (its bus address kept), and raw bytes into its
 * register file from reg on; -1 when which is unknown or the bytes run past 0xFF. */
int ah_fast_baro_power_on(int which);
int ah_fast_baro_poke(int which, uint8_t reg, const uint8_t *data, uint16_t n);

/* The BMP180's conversions give these raw codes instead of the truth's (UT 16 bits, UP 19
 * bits: a datasheet example through the driver); a negative value goes back to the truth. */
int ah_fast_bmp180_raw_override(int64_t ut, int64_t up);

/* The register file (256 bytes into out); returns the register pointer, -1 when which
 * is unknown. */
int ah_fast_baro_regs(int which, uint8_t *out);

/* Bus transfers the chips refused (NAK on data). */
uint32_t ah_fast_baros_refusals(void);

#ifdef __cplusplus
}
#endif
