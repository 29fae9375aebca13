// mission_bench.cpp — CPU cost of one Mission::step (firmware/src/mission/) on the
// Cortex-M7 under qemu (`make mission-bench`), over a whole scripted pick-and-place
// (a first-order follower of the setpoints stands in for the vehicle; only the
// step itself is counted). Prints figures, never gates.
#include <cstdio>

#include "mission/mission.h"

extern "C" unsigned long long ah_test_counter(void);
extern "C" const char *ah_test_counter_unit(void);

using namespace ah::mission;

int main()
{
    Mission m;
    Description d;
    Input in;
    in.pos[2] = 0.33;
    const double dt = 0.002, tau = 0.1, mass = 1.58, g = 9.80665;
    double load = 0.0;
    if (m.start(d, in) != StartResult::Ok) {
        std::printf("mission bench: start refused\n");
        return 1;
    }
    const double pick_z = d.pallet[2] + d.hook_in_loop + d.hook_drop;
    const double place_z = d.place[2] + d.hook_in_loop + d.hook_drop;
    unsigned long long total = 0, worst = 0;
    unsigned long steps = 0;
    while (m.phase() != Phase::Done && steps < 200000) {
        in.now_us += 2000;
        in.thrust_z = (mass + load) * g;
        const unsigned long long c0 = ah_test_counter();
        const Output &o = m.step(in);
        const unsigned long long c = ah_test_counter() - c0;
        total += c;
        if (c > worst) worst = c;
        ++steps;
        for (int j = 0; j < 3; ++j) {
            double nxt = in.pos[j] + (o.pos[j] - in.pos[j]) * dt / tau;
            if (j == 2 && nxt < 0.33) nxt = 0.33;
            in.vel[j] = (nxt - in.pos[j]) / dt;
            in.pos[j] = nxt;
        }
        for (int j = 0; j < 2; ++j) in.joints[j] += (o.joints[j] - in.joints[j]) * dt / 0.05;
        if (o.phase == Phase::Lift && in.pos[2] > pick_z + 0.05) load = d.pallet_mass;
        if (o.phase == Phase::Place && in.pos[2] < place_z + 0.03) load = 0.0;
    }
    const Output &o = m.output();
    std::printf("mission step: %llu %s mean, %llu worst over %lu steps (%.1f s simulated, ended %s, success %d)\n",
                steps ? total / steps : 0ULL, ah_test_counter_unit(), worst, steps, steps * dt,
                phase_name(o.phase), o.success ? 1 : 0);
    return o.success ? 0 : 1;
}
