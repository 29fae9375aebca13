// sim_instance.cpp — the instances of the host library (see sim_instance.h) and the
// sim clock behind hal::micros(), which is the selected instance's: it moves only when
// the caller advances it or a simulated bus transfer consumes time, so every timeout is
// measured in sim time.
#include "sim_instance.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "hal/hal.h"
#include "mavlink/mav.h"
#include "sim_hal.h"

namespace ah::sim {

struct Instance {
    uint32_t now_us = 0;
    void *slots[detail::kMaxSlots] = {};
    void (*destroy[detail::kMaxSlots])(void *) = {};
    // the MAVLink library's per-channel parser state lives in the firmware's own arrays
    // (mavlink/mav_channels.cpp, one board's worth): an instance keeps its copy while
    // another one is selected (zero = parser idle, as at power-on)
    mavlink_status_t mav_status[MAVLINK_COMM_NUM_BUFFERS] = {};
    mavlink_message_t mav_buffer[MAVLINK_COMM_NUM_BUFFERS] = {};
};

namespace {
Instance g_default;
Instance *g_current = &g_default;
int g_slots = 0;
// The live instances: a caller may hand back a handle it kept (Python's "select the one
// that was selected before") after a garbage collection in between freed it; such a
// handle selects the default instance instead of reading freed memory.
constexpr int kMaxLive = 1024;
Instance *g_live[kMaxLive];
int g_live_n = 0;

int live_index(const Instance *p)
{
    for (int i = 0; i < g_live_n; ++i)
        if (g_live[i] == p) return i;
    return -1;
}
}  // namespace

namespace detail {
int new_slot()
{
    if (g_slots >= kMaxSlots) {
        std::fputs("sim_instance: more per-instance state types than kMaxSlots\n", stderr);
        std::abort();  // a build with a new state type and too few slots: fails the first test loudly
    }
    return g_slots++;
}
void *slot(int id) { return g_current->slots[id]; }
void set_slot(int id, void *p, void (*destroy)(void *))
{
    g_current->slots[id] = p;
    g_current->destroy[id] = destroy;
}
}  // namespace detail

namespace {
void switch_to(Instance *next)
{
    if (next == g_current) return;
    std::memcpy(g_current->mav_status, m_mavlink_status, sizeof m_mavlink_status);
    std::memcpy(g_current->mav_buffer, m_mavlink_buffer, sizeof m_mavlink_buffer);
    std::memcpy(m_mavlink_status, next->mav_status, sizeof m_mavlink_status);
    std::memcpy(m_mavlink_buffer, next->mav_buffer, sizeof m_mavlink_buffer);
    g_current = next;
}
}  // namespace

Instance *new_instance()
{
    if (g_live_n >= kMaxLive) return nullptr;
    Instance *const inst = new Instance();
    g_live[g_live_n++] = inst;
    return inst;
}

void free_instance(Instance *inst)
{
    const int at = live_index(inst);
    if (at < 0) return;  // nullptr, the default instance, or one already freed
    g_live[at] = g_live[--g_live_n];
    Instance *const keep = g_current == inst ? &g_default : g_current;
    switch_to(inst);  // destructors run with their own instance selected
    for (int i = detail::kMaxSlots - 1; i >= 0; --i)
        if (inst->slots[i] != nullptr) inst->destroy[i](inst->slots[i]);
    switch_to(keep);
    delete inst;
}


Instance *select_instance(Instance *inst)
{
    Instance *const prev = g_current;
    switch_to(inst != nullptr && live_index(inst) >= 0 ? inst : &g_default);
    return prev;
}

Instance *current_instance() { return g_current; }

void set_time_us(uint32_t t) { g_current->now_us = t; }
void advance_us(uint32_t us) { g_current->now_us += us; }

}  // namespace ah::sim

namespace ah::hal {
uint32_t micros() { return sim::g_current->now_us; }
// The firmware's console (on the Teensy, the USB serial port) is diagnostics here: stderr, so that
// the stdout of the programs that host this library (the CLI, its --json) holds their own output.
void debug_write(const char *text) { std::fputs(text, stderr); }
}  // namespace ah::hal
