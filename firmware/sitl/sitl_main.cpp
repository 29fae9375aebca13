// sitl_main.cpp — the firmware built for the host (SITL). Host-only code: POSIX
// stdio and argument parsing live here, never in firmware/src.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "app/app.h"
#include "hal/hal.h"

namespace ah::hal {
namespace {
uint32_t g_sim_us = 0;  // SITL owns the clock: it advances in lockstep with the loop
}
uint32_t micros() { return g_sim_us; }
void debug_write(const char *text) { std::fputs(text, stdout); }
void sim_advance_us(uint32_t us) { g_sim_us += us; }
}  // namespace ah::hal

int main(int argc, char **argv)
{
    // usage: aerohook_sitl [seconds]  — spins the body at a constant rate and
    // prints the attitude the firmware integrated against the closed form.
    const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
    const double omega[3] = {0.0, 0.0, 1.0};
    const double dt = 1e-3;
    ah::app::setup();
    const long steps = std::lround(seconds / dt);
    for (long k = 0; k < steps; ++k) {
        ah::app::step(omega, dt);
        ah::hal::sim_advance_us(1000u);
    }
    const auto &s = ah::app::status();
    const double angle = omega[2] * seconds;
    std::printf("sitl: %lu loops in %.3f s simulated; q = [%.9f %.9f %.9f %.9f]; closed form z-angle %.6f rad -> q_w %.9f\n",
                static_cast<unsigned long>(s.loops), ah::hal::micros() * 1e-6, s.q[0], s.q[1], s.q[2], s.q[3], angle,
                std::cos(angle / 2));
    return std::fabs(s.q[0] - std::cos(angle / 2)) < 1e-9 ? 0 : 1;
}
