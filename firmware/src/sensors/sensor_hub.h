// sensor_hub.h — owns the sensor drivers and selects (fuses nothing): primary IMU
// LSM6DSOX, fallback MPU6050 when the primary's health fails; likewise LIS3MDL ->
// GY-87 magnetometer (HMC5883L or QMC5883L, detected) and BMP388 -> BMP180.
// Outputs are rotated from each chip's frame into the body frame {B} (FLU) by fixed
// rotation matrices (chip -> body, row-major), part of the configuration.
//
// One update() per main-loop pass: the active IMU is read every pass; the standby
// IMU, the magnetometers and the barometers share a round-robin slot (one of them
// per pass), which bounds the bus time of a pass. A failed primary IMU is replaced
// in the same pass its health fails (<= 3 failed reads = 3 ms at 1 kHz); it takes
// over again after it has been healthy for return_hold_us.
#pragma once

#include <cstdint>

#include "drivers/bmp180.h"
#include "drivers/bmp388.h"
#include "drivers/hmc5883l.h"
#include "drivers/lis3mdl.h"
#include "drivers/lsm6dsox.h"
#include "drivers/mpu6050.h"
#include "drivers/qmc5883l.h"

namespace ah::sensors {

enum class Source : uint8_t { none = 0, primary = 1, fallback = 2 };
enum class Gy87Mag : uint8_t { unknown = 0, hmc5883l = 1, qmc5883l = 2 };

// Which of a primary/fallback pair is in use, and how often that changed.
struct Selection {
    Source active;
    uint32_t failovers;       // primary -> fallback switches
    uint32_t failbacks;       // fallback -> primary switches
    uint32_t switches;        // every change of `active` (also to/from none)
    uint32_t last_switch_us;  // time of the last change
    uint32_t primary_ok_since_us;
    bool primary_ok;
};

struct HubConfig {
    hal::I2cBus *lsm_bus = nullptr;     // LSM6DSOX
    hal::I2cBus *gy87_bus = nullptr;    // MPU6050 + its magnetometer (bypass) + BMP180
    hal::I2cBus *lis_bus = nullptr;     // LIS3MDL
    hal::I2cBus *bmp388_bus = nullptr;  // BMP388
    uint8_t lsm_addr = drivers::Lsm6dsox::kAddrSa0Low;
    uint8_t mpu_addr = drivers::Mpu6050::kAddrAd0Low;
    uint8_t lis_addr = drivers::Lis3mdl::kAddrSa1Low;
    uint8_t bmp388_addr = drivers::Bmp388::kAddrSdoLow;
    drivers::Lsm6dsox::Config lsm{8, 16, 2000, {1000, 8000, 20000}};
    drivers::Mpu6050::Config mpu{16, 2000, 1, 0, true, {1000, 8000, 20000}};
    drivers::Lis3mdl::Config lis{};
    drivers::Hmc5883l::Config hmc{};
    drivers::Qmc5883l::Config qmc{};
    drivers::Bmp388::Config bmp388{};
    drivers::Bmp180::Config bmp180{};
    // chip -> body rotations (row-major 3x3)
    double R_lsm[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double R_mpu[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double R_lis[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double R_gy87_mag[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    uint32_t return_hold_us = 100000;
};

struct HubOutput {
    drivers::ImuSample imu;  // body frame
    drivers::MagSample mag;  // body frame
    drivers::BaroSample baro;
    bool imu_fresh;  // a new IMU sample arrived in the last update()
    bool mag_fresh;
    bool baro_fresh;
    Selection imu_sel;
    Selection mag_sel;
    Selection baro_sel;
    Gy87Mag gy87_mag;
    uint32_t updates;
    // an IMU whose output repeats itself bit for bit (a latched-up chip, a frozen output
    // register: live MEMS noise flips LSBs every sample) for kStuckSamples samples: the
    // selection treats it as unhealthy while the other IMU is live
    bool lsm_stuck;
    bool mpu_stuck;
    bool lsm_varied;  // its samples have been seen to change (only such a chip counts as live)
    bool mpu_varied;
    // each IMU's verdict for the selection (imu_health): healthy, and not stuck while the
    // other lives; SYS_STATUS reports them as the first and second gyro / accelerometer
    bool lsm_ok;
    bool mpu_ok;
};

// Bit-identical consecutive IMU samples (all six axes) of one chip.
struct StuckWatch {
    double last[6] = {};
    uint16_t same = 0;
    bool seen = false;
    bool varied = false;  // two consecutive samples differed at least once
    // counts a new sample; true once the last kStuckSamples were identical
    bool update(const drivers::ImuSample &s);
    static constexpr uint16_t kStuckSamples = 20;  // 20 ms active, 80 ms as the standby
};

class SensorHub {
public:
    // false when a driver configuration is invalid or a bus is missing
    bool setup(const HubConfig &cfg);
    void update();
    const HubOutput &output() const { return out_; }

    drivers::Lsm6dsox &lsm() { return lsm_; }
    drivers::Mpu6050 &mpu() { return mpu_; }
    drivers::Lis3mdl &lis() { return lis_; }
    drivers::Hmc5883l &hmc() { return hmc_; }
    drivers::Qmc5883l &qmc() { return qmc_; }
    drivers::Bmp388 &bmp388() { return bmp388_; }
    drivers::Bmp180 &bmp180() { return bmp180_; }

private:
    bool gy87_mag_healthy() const;
    bool update_gy87_mag();
    void detect_gy87_mag();

    HubConfig cfg_{};
    drivers::Lsm6dsox lsm_;
    drivers::Mpu6050 mpu_;
    drivers::Lis3mdl lis_;
    drivers::Hmc5883l hmc_;
    drivers::Qmc5883l qmc_;
    drivers::Bmp388 bmp388_;
    drivers::Bmp180 bmp180_;
    HubOutput out_{};
    uint8_t slot_ = 0;
    bool mag_turn_lis_ = true;
    StuckWatch lsm_watch_, mpu_watch_;
};

// IMU health for the selection: a stuck chip counts as failed only while the other chip is
// live (healthy, not stuck, its output seen to change); with both stuck the selection stays
// (the failsafe's stuck monitor takes it from there).
void imu_health(bool lsm_healthy, bool lsm_stuck, bool lsm_varied, bool mpu_healthy, bool mpu_stuck, bool mpu_varied,
                bool &lsm_ok, bool &mpu_ok);

// Selection step, exposed for tests: switch to the fallback as soon as the primary
// is unhealthy, back only after the primary was healthy for hold_us.
void select_source(Selection &s, bool primary_healthy, bool fallback_healthy, uint32_t now, uint32_t hold_us);

}  // namespace ah::sensors
