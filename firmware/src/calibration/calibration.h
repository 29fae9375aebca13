// calibration.h — on-board sensor calibration, a pure unit (no HAL, no heap): the
// flight application feeds it samples and the time, and reads back results.
//
// PowerOnGyroBias: thesis 4.4 — the gyro bias is the sample mean of the rates at
// rest (eq 4.6), re-estimated at every power-on because it drifts with temperature.
// A window of `window_us` is averaged; a window in which the vehicle turned (rate
// spread or excursion beyond the limits) is thrown away and a new one started, so
// the estimate never holds motion. Until a window is accepted the vehicle refuses
// to arm.
//
// PreflightCal: the jobs of MAV_CMD_PREFLIGHT_CALIBRATION.
//   Gyro   mean of the raw rates over `still_us` at rest (eq 4.6) -> CAL_GYR_*OFF
//   Level  mean of the raw specific force at rest, level: minus [0, 0, g] (eq 4.6,
//          gravity on +z) -> CAL_ACC_*OFF
//   Mag    collects raw fields while the vehicle is turned; the coverage is the
//          share of 26 directions (cube faces, edges, corners) around the running
//          centre that have samples; done at `mag_coverage` (or failed after
//          `mag_timeout_us`). The hard-iron offset is the sphere fit
//          |m - o|^2 = r^2, linear in (o, r^2 - |o|^2): 4 normal equations. The
//          soft-iron matrix needs the ground station's ellipsoid fit
//          (aerohook calibrate mag --live), which sets CAL_MAG_* afterwards.
#pragma once

#include <cstdint>

namespace ah::cal {

// Running mean / variance / extremes of 3-vectors (Welford).
struct Stats3 {
    uint32_t n = 0;
    double mean[3] = {};
    double m2[3] = {};
    double lo[3] = {}, hi[3] = {};
    void reset() { *this = Stats3{}; }
    void add(const double v[3]);
    double stddev(int i) const;
    double span(int i) const { return n ? hi[i] - lo[i] : 0.0; }
};

struct StillLimits {
    double gyro_std = 0.02;    // rad/s: per-axis standard deviation over the window
    double gyro_span = 0.15;   // rad/s: per-axis max - min over the window
};

class PowerOnGyroBias {
public:
    enum class State : uint8_t { Off, Collecting, Done };
    void begin(bool enabled, uint32_t window_us, const StillLimits &lim, uint32_t now_us);
    // One gyro sample [rad/s] (after the stored offsets). True when a window closed:
    // then done() (accepted) or moved() (rejected, a new window runs).
    bool add(const double gyro[3], uint32_t now_us);
    bool done() const { return state_ == State::Done; }
    bool pending() const { return state_ == State::Collecting; }
    bool moved() const { return moved_; }
    uint32_t rejected_windows() const { return rejected_; }
    const double *bias() const { return bias_; }

private:
    State state_ = State::Off;
    StillLimits lim_{};
    uint32_t window_us_ = 0, start_us_ = 0, rejected_ = 0;
    bool moved_ = false;
    Stats3 s_{};
    double bias_[3] = {};
};

enum class Job : uint8_t { None = 0, Gyro = 1, Mag = 2, Level = 3 };
enum class JobState : uint8_t { Idle, Running, Done, Failed };

struct PreflightConfig {
    uint32_t still_us = 2000000;        // gyro / level: averaging time at rest
    StillLimits still{};
    double gravity = 9.80665;           // m/s^2
    double level_tol = 0.5;             // m/s^2: | |a| - g | allowed
    double level_tilt = 0.17;           // rad: the level job refuses more tilt (10 deg)
    double mag_coverage = 0.9;          // share of the 26 directions that ends the collection
    uint32_t mag_min_samples = 200;
    uint32_t mag_timeout_us = 120000000;
};

class PreflightCal {
public:
    void configure(const PreflightConfig &c) { cfg_ = c; }
    // Starts a job (a running one is replaced by nothing: the caller refuses while busy).
    void start(Job job, uint32_t now_us);
    void cancel();
    void add_imu(const double gyro[3], const double accel[3], uint32_t now_us);  // raw samples
    void add_mag(const double field[3], uint32_t now_us);                        // raw field [T]
    // Advances the timeouts; true once when the job just finished (done() / failed()).
    bool poll(uint32_t now_us);
    bool running() const { return state_ == JobState::Running; }
    Job job() const { return job_; }
    JobState state() const { return state_; }
    int progress_pct() const;
    double coverage() const;
    // Gyro: rate offsets; Level: accelerometer offsets; Mag: hard-iron offset [T].
    const double *result() const { return result_; }
    double mag_radius() const { return mag_r_; }
    const char *failure() const { return why_; }

private:
    void finish(bool ok, const char *why);
    bool solve_sphere();

    PreflightConfig cfg_{};
    Job job_ = Job::None;
    JobState state_ = JobState::Idle;
    bool finished_event_ = false;
    uint32_t start_us_ = 0, last_us_ = 0;
    Stats3 g_{}, a_{};
    // magnetometer: sums of the sphere fit's normal equations, seen directions
    double ata_[4][4] = {}, atb_[4] = {};
    Stats3 m_{};
    uint32_t seen_ = 0;  // bit k: direction k has a sample
    double result_[3] = {};
    double mag_r_ = 0.0;
    const char *why_ = "";
};

}  // namespace ah::cal
