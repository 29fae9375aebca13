/* sim_fast_qmc.h — extern "C" surface of the C++ QMC5883L register model (sim_fast_qmc.cpp),
 * the GY-87 clones' magnetometer. Driven from Python (host/aerohook/sim/devices/fast_qmc.py
 * reads this header itself: keep it plain C, no macros, no inline functions). One chip per
 * simulation instance, reached through the Python side's bus (ah_fast_qmc_transfer). */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Power-on: register file at its reset values, default truth. */
void ah_fast_qmc_power_on(void);
/* Field [T] (chip frame) and temperature [degC]; -1 and nothing changed when not finite. */
int ah_fast_qmc_set_truth(double x, double y, double z, double temp_c);
/* One transfer (sub-address, written bytes, then nrx bytes read): 0 ok, -1 bad arguments. */
int ah_fast_qmc_transfer(uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx);
/* The register file (256 bytes into out); returns the register pointer. */
int ah_fast_qmc_regs(uint8_t *out);
/* Raw bytes into the register file from reg on (what a different part would hold); -1 past 0xFF. */
int ah_fast_qmc_poke(uint8_t reg, const uint8_t *data, uint16_t n);

#ifdef __cplusplus
}
#endif
