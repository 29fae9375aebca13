/* sim_fast_chips.h — extern "C" surface of the C++ LSM6DSOX, MPU6050, LIS3MDL and
 * HMC5883L register models (sim_fast_chips.cpp), the SITL's fast path for the IMUs and
 * magnetometers on the sim I2C bus. host/aerohook/sim/devices/fast_chips.py reads this
 * header itself (aerohook.fwlib.header_cdef("sim_fast_chips.h")): keep it plain C (no
 * macros, no inline functions). which: 0 LSM6DSOX, 1 MPU6050, 2 LIS3MDL, 3 HMC5883L. */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Both IMUs to power-on state with default truth, answering Wire at these addresses
 * (0xFF: that chip stays with the callback); the magnetometers go off
 * (ah_fast_mags_enable). Setting the I2C callback turns all of them off again. */
void ah_fast_chips_enable(uint8_t lsm_addr, uint8_t mpu_addr);
void ah_fast_chips_disable(void);

/* The SITL's per-step call: the same specific force [m/s^2] and rate [rad/s] (chip
 * frame) into both IMUs. -1 and nothing changed when a value is not finite. */
int ah_fast_imu_set_truth(double fx, double fy, double fz, double wx, double wy, double wz);

/* Truth of one IMU (which 0 or 1, temperature included); -1 when not finite or which
 * is unknown. */
int ah_fast_chip_set_truth(int which, const double f[3], const double w[3], double temp_c);

/* One transfer straight to an IMU (what the bus does), for tests: 0 ok, 2 when the
 * chip refused (a gyro full-scale code without a scale; the transfer stops there), -1 bad arguments. */
int ah_fast_chip_transfer(int which, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx);

/* The register file of chip which (0..3; 256 bytes into out); returns its register
 * pointer, -1 when which is unknown. */
int ah_fast_chip_regs(int which, uint8_t *out);

/* One chip (0..3) back to power-on with default truth (its bus address kept), and raw bytes
 * into its register file from reg on; -1 when which is unknown or the bytes run past 0xFF. */
int ah_fast_chip_power_on(int which);
int ah_fast_chip_poke(int which, uint8_t reg, const uint8_t *data, uint16_t n);

/* MPU6050 INT_PIN_CFG.I2C_BYPASS_EN and not USER_CTRL.I2C_MST_EN: the GY-87
 * magnetometer is on the host bus. */
int ah_fast_mpu_bypass(void);

/* Transfers the fast chips refused (NAK on data). */
uint32_t ah_fast_chips_refusals(void);

/* The magnetometers at power-on, answering Wire at these addresses (0xFF: off); the
 * HMC5883L only behind the fast MPU6050's bypass. Call after ah_fast_chips_enable. */
void ah_fast_mags_enable(uint8_t lis_addr, uint8_t hmc_addr);

/* The per-update call: the same field [T] (chip frame) into both magnetometers; -1 and
 * nothing changed when not finite. */
int ah_fast_mags_set_field(double x, double y, double z);

/* For tests: the truth of one magnetometer (2 LIS3MDL with temperature, 3 HMC5883L;
 * -1 when not finite or which is unknown) and one transfer straight to it (0 ok, -1 bad
 * arguments). */
int ah_fast_mag_set_truth(int which, double x, double y, double z, double temp_c);
int ah_fast_mag_transfer(int which, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx);

#ifdef __cplusplus
}
#endif
