// calibration.cpp — see calibration.h.
#include "calibration/calibration.h"

#include <cmath>
#include "hal/flashmem.h"

namespace ah::cal {

namespace {

// 26 unit directions: the cube's faces, edges and corners (unnormalised is fine for
// the nearest-direction test below: each is compared by the cosine)
AH_FLASHMEM int nearest_direction(const double d[3])
{
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(n > 0.0)) return -1;
    int best = -1;
    double best_c = -2.0;
    int k = 0;
    for (int i = -1; i <= 1; ++i) {
        for (int j = -1; j <= 1; ++j) {
            for (int l = -1; l <= 1; ++l) {
                if (i == 0 && j == 0 && l == 0) continue;
                const double m = std::sqrt(static_cast<double>(i * i + j * j + l * l));
                const double c = (i * d[0] + j * d[1] + l * d[2]) / (m * n);
                if (c > best_c) {
                    best_c = c;
                    best = k;
                }
                ++k;
            }
        }
    }
    return best;
}

bool still(const Stats3 &s, const StillLimits &lim)
{
    for (int i = 0; i < 3; ++i) {
        if (!(s.stddev(i) <= lim.gyro_std && s.span(i) <= lim.gyro_span)) return false;
    }
    return true;
}

AH_FLASHMEM int popcount26(uint32_t v)
{
    int n = 0;
    for (; v; v &= v - 1) ++n;
    return n;
}

}  // namespace

void Stats3::add(const double v[3])
{
    ++n;
    for (int i = 0; i < 3; ++i) {
        const double d = v[i] - mean[i];
        mean[i] += d / n;
        m2[i] += d * (v[i] - mean[i]);
        if (n == 1 || v[i] < lo[i]) lo[i] = v[i];
        if (n == 1 || v[i] > hi[i]) hi[i] = v[i];
    }
}

double Stats3::stddev(int i) const { return n > 1 ? std::sqrt(m2[i] / n) : 0.0; }  // eq 4.7 (1/n)

// ------------------------------------------------------------------ power-on gyro bias
AH_FLASHMEM void PowerOnGyroBias::begin(bool enabled, uint32_t window_us, const StillLimits &lim, uint32_t now_us)
{
    state_ = enabled ? State::Collecting : State::Off;
    lim_ = lim;
    window_us_ = window_us;
    start_us_ = now_us;
    rejected_ = 0;
    moved_ = false;
    s_.reset();
    for (double &b : bias_) b = 0.0;
}

bool PowerOnGyroBias::add(const double gyro[3], uint32_t now_us)
{
    if (state_ != State::Collecting) return false;
    if (!(std::isfinite(gyro[0]) && std::isfinite(gyro[1]) && std::isfinite(gyro[2]))) return false;
    if (s_.n == 0) start_us_ = now_us;
    s_.add(gyro);
    if (static_cast<uint32_t>(now_us - start_us_) < window_us_ || s_.n < 10) return false;
    if (still(s_, lim_)) {
        for (int i = 0; i < 3; ++i) bias_[i] = s_.mean[i];  // eq 4.6
        state_ = State::Done;
        moved_ = false;
    } else {
        ++rejected_;
        moved_ = true;
    }
    s_.reset();
    return true;
}

// ------------------------------------------------------------------ preflight calibration
AH_FLASHMEM void PreflightCal::start(Job job, uint32_t now_us)
{
    job_ = job;
    state_ = job == Job::None ? JobState::Idle : JobState::Running;
    finished_event_ = false;
    start_us_ = last_us_ = now_us;
    g_.reset();
    a_.reset();
    m_.reset();
    for (auto &row : ata_)
        for (double &v : row) v = 0.0;
    for (double &v : atb_) v = 0.0;
    seen_ = 0;
    for (double &v : result_) v = 0.0;
    mag_r_ = 0.0;
    why_ = "";
}

AH_FLASHMEM void PreflightCal::cancel()
{
    if (state_ == JobState::Running) finish(false, "cancelled");
}

AH_FLASHMEM void PreflightCal::finish(bool ok, const char *why)
{
    state_ = ok ? JobState::Done : JobState::Failed;
    why_ = why;
    finished_event_ = true;
}

void PreflightCal::add_imu(const double gyro[3], const double accel[3], uint32_t now_us)
{
    if (state_ != JobState::Running || (job_ != Job::Gyro && job_ != Job::Level)) return;
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(gyro[i]) || !std::isfinite(accel[i])) return;
    }
    last_us_ = now_us;
    g_.add(gyro);
    a_.add(accel);
    if (static_cast<uint32_t>(now_us - start_us_) < cfg_.still_us || g_.n < 10) return;
    if (!still(g_, cfg_.still)) {
        finish(false, "vehicle moved: keep it still");
        return;
    }
    if (job_ == Job::Gyro) {
        for (int i = 0; i < 3; ++i) result_[i] = g_.mean[i];  // eq 4.6
        finish(true, "");
        return;
    }
    const double *a = a_.mean;
    const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    if (!(std::fabs(n - cfg_.gravity) <= cfg_.level_tol)) {
        finish(false, "accelerometer does not read g");
    } else if (!(std::acos(a[2] / n) <= cfg_.level_tilt)) {
        finish(false, "not level (or upside down)");
    } else {
        result_[0] = a[0];  // eq 4.6 with gravity on +z removed
        result_[1] = a[1];
        result_[2] = a[2] - cfg_.gravity;
        finish(true, "");
    }
}

void PreflightCal::add_mag(const double f[3], uint32_t now_us)
{
    if (state_ != JobState::Running || job_ != Job::Mag) return;
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(f[i])) return;
    }
    last_us_ = now_us;
    m_.add(f);
    // sphere fit |m|^2 = 2 m.o + c: rows [2x 2y 2z 1], right-hand side |m|^2
    const double row[4] = {2.0 * f[0], 2.0 * f[1], 2.0 * f[2], 1.0};
    const double rhs = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) ata_[i][j] += row[i] * row[j];
        atb_[i] += row[i] * rhs;
    }
    double d[3];
    for (int i = 0; i < 3; ++i) d[i] = f[i] - 0.5 * (m_.lo[i] + m_.hi[i]);  // about the mid-range centre
    const int k = nearest_direction(d);
    if (k >= 0 && m_.n > 10) seen_ |= 1u << k;
}

double PreflightCal::coverage() const { return popcount26(seen_) / 26.0; }

AH_FLASHMEM int PreflightCal::progress_pct() const
{
    if (state_ == JobState::Done) return 100;
    if (job_ == Job::Mag) {
        const double p = coverage() / cfg_.mag_coverage;
        return static_cast<int>(100.0 * (p < 1.0 ? p : 1.0));
    }
    const double p = static_cast<double>(static_cast<uint32_t>(last_us_ - start_us_)) / cfg_.still_us;
    return static_cast<int>(100.0 * (p < 1.0 ? p : 1.0));
}

AH_FLASHMEM bool PreflightCal::solve_sphere()
{
    // Gaussian elimination with partial pivoting on the 4 x 4 normal equations
    double a[4][5];
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) a[i][j] = ata_[i][j];
        a[i][4] = atb_[i];
    }
    for (int c = 0; c < 4; ++c) {
        int p = c;
        for (int r = c + 1; r < 4; ++r) {
            if (std::fabs(a[r][c]) > std::fabs(a[p][c])) p = r;
        }
        if (!(std::fabs(a[p][c]) > 1e-30)) return false;
        for (int j = 0; j < 5; ++j) {
            const double t = a[c][j];
            a[c][j] = a[p][j];
            a[p][j] = t;
        }
        for (int r = 0; r < 4; ++r) {
            if (r == c) continue;
            const double f = a[r][c] / a[c][c];
            for (int j = c; j < 5; ++j) a[r][j] -= f * a[c][j];
        }
    }
    double x[4];
    for (int i = 0; i < 4; ++i) x[i] = a[i][4] / a[i][i];
    const double r2 = x[3] + x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    if (!(r2 > 0.0) || !std::isfinite(r2)) return false;
    for (int i = 0; i < 3; ++i) result_[i] = x[i];
    mag_r_ = std::sqrt(r2);
    return true;
}

bool PreflightCal::poll(uint32_t now_us)
{
    if (state_ == JobState::Running && job_ == Job::Mag) {
        if (coverage() >= cfg_.mag_coverage && m_.n >= cfg_.mag_min_samples) {
            if (solve_sphere()) finish(true, "");
            else finish(false, "sphere fit failed");
        } else if (static_cast<uint32_t>(now_us - start_us_) >= cfg_.mag_timeout_us) {
            finish(false, "timeout: turn the vehicle through every orientation");
        }
    }
    const bool ev = finished_event_;
    finished_event_ = false;
    return ev;
}

}  // namespace ah::cal
