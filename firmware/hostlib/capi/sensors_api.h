/* sensors_api.h — extern "C" surface of the sensor drivers, the sensor hub and the
 * sim I2C HAL in the firmware host library (libah_fw.so). Python reads
 * this header itself (aerohook.fwlib.header_cdef): keep it plain C. */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* driver kinds */
enum { AH_DRV_LSM6DSOX = 0, AH_DRV_LIS3MDL = 1, AH_DRV_MPU6050 = 2, AH_DRV_HMC5883L = 3, AH_DRV_QMC5883L = 4,
       AH_DRV_BMP388 = 5, AH_DRV_BMP180 = 6, AH_DRV_COUNT = 7 };

typedef int (*ah_sim_i2c_cb)(uint8_t port, uint8_t addr, uint32_t now_us, const uint8_t *tx, uint16_t ntx,
                             uint8_t *rx, uint16_t nrx);

typedef struct { uint32_t transfers, failures, recoveries, busy_us; } ah_sim_i2c_stats;

typedef struct {
    uint32_t transfers, errors, consecutive_failures, last_good_us, last_sample_us, recoveries, reinits;
    uint8_t last_status, online, healthy;
} ah_fw_health;

typedef struct { double accel[3], gyro[3], temp_c; uint32_t t_us; uint8_t saturated; } ah_fw_imu;
typedef struct { double field[3], temp_c; uint32_t t_us; uint8_t saturated; } ah_fw_mag;
typedef struct { double pressure_pa, temp_c; uint32_t t_us; } ah_fw_baro;

/* per-kind meaning of a..e: LSM6DSOX odr_code, accel_g, gyro_dps; LIS3MDL range_gauss,
 * perf_mode; MPU6050 accel_g, gyro_dps, dlpf_cfg, smplrt_div, bypass; HMC5883L gain, rate,
 * avg codes; QMC5883L range_gauss, odr_code, osr_code; BMP388 osr_p, osr_t, iir; BMP180 oss */
typedef struct { int32_t a, b, c, d, e; uint32_t timeout_us, stale_us, retry_us; } ah_fw_drv_config;

typedef struct { uint8_t active; uint32_t failovers, failbacks, switches, last_switch_us; } ah_fw_selection;

typedef struct {
    uint8_t lsm_port, gy87_port, lis_port, bmp388_port;
    uint8_t lsm_addr, mpu_addr, lis_addr, bmp388_addr;
    double R_lsm[9], R_mpu[9], R_lis[9], R_gy87_mag[9];
    uint32_t return_hold_us;
} ah_fw_hub_config;

typedef struct {
    ah_fw_imu imu;
    ah_fw_mag mag;
    ah_fw_baro baro;
    uint8_t imu_fresh, mag_fresh, baro_fresh, gy87_mag;
    ah_fw_selection imu_sel, mag_sel, baro_sel;
    uint32_t updates;
    uint8_t lsm_stuck, mpu_stuck, lsm_ok, mpu_ok;  /* each IMU's stuck watch and the selection's verdict */
} ah_fw_hub_out;

/* sim clock and bus */
uint32_t ah_sim_time_us(void);
void ah_sim_set_time_us(uint32_t t);
void ah_sim_advance_us(uint32_t us);
void ah_sim_i2c_set_callback(ah_sim_i2c_cb cb);
void ah_sim_i2c_set_fault(uint8_t port, uint8_t addr, int fault);
void ah_sim_i2c_clear_faults(void);
/* A new vehicle: every bus's statistics and outcome counters back to zero. */
void ah_sim_i2c_reset_counters(void);
void ah_sim_i2c_set_clock(uint8_t port, uint32_t hz);
void ah_sim_i2c_get_stats(uint8_t port, ah_sim_i2c_stats *out);
int ah_sim_i2c_transfer(uint8_t port, uint8_t addr, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                        uint32_t timeout_us);
int ah_sim_i2c_recover(uint8_t port);

/* sim GPIO and watchdog (through the firmware-facing hal calls) */
void ah_sim_gpio_mode(uint8_t pin, int mode);
void ah_sim_gpio_write(uint8_t pin, int high);
int ah_sim_gpio_read(uint8_t pin);
void ah_sim_watchdog_start(uint32_t timeout_ms);
void ah_sim_watchdog_kick(void);
/* 1 when the watchdog runs and was not kicked within its timeout (the MCU would reset) */
int ah_sim_watchdog_expired(void);
void ah_sim_watchdog_set_reset_cause(int bitten);
int ah_sim_watchdog_caused_reset(void);

/* one standalone instance of each driver */
int ah_fw_drv_attach(int kind, uint8_t port, uint8_t addr, const ah_fw_drv_config *cfg);
int ah_fw_drv_begin(int kind);
int ah_fw_drv_probe(int kind);
int ah_fw_drv_update(int kind);
int ah_fw_drv_reset(int kind);
int ah_fw_drv_health(int kind, ah_fw_health *out);
int ah_fw_drv_imu(int kind, ah_fw_imu *out);
int ah_fw_drv_mag(int kind, ah_fw_mag *out);
int ah_fw_drv_baro(int kind, ah_fw_baro *out);
int ah_fw_drv_lsb(int kind, double out[2]);

/* compensation formulas on their own */
void ah_fw_bmp180_compensate(const uint8_t eeprom[22], int32_t ut, int32_t up, uint8_t oss, int32_t *t_01c,
                             int32_t *p_pa);
void ah_fw_bmp388_compensate(const uint8_t nvm[21], uint32_t ut, uint32_t up, double *t_c, double *p_pa);

/* sensor hub */
int ah_fw_hub_setup(const ah_fw_hub_config *cfg);
void ah_fw_hub_update(void);
void ah_fw_hub_output(ah_fw_hub_out *out);
int ah_fw_hub_health(int kind, ah_fw_health *out);

#ifdef __cplusplus
}
#endif
