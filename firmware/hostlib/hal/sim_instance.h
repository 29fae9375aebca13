// sim_instance.h — one simulated board per instance. Everything the host library keeps
// between calls (the sim clock, the I2C buses and their faults, GPIO and watchdog, the
// chip models, the flight application and its parameter storage, the driver wrappers)
// lives in the selected Instance, so two simulations can run side by side in one
// process: the C surface (capi/instance_api.h) creates instances and selects the one
// the next calls act on; the lockstep stepper takes its instance as an argument.
// Host-only C++; Python never reads this header.
#pragma once

#include <cstdint>

namespace ah::sim {

struct Instance;

namespace detail {
constexpr int kMaxSlots = 32;
int new_slot();
void *slot(int id);
void set_slot(int id, void *p, void (*destroy)(void *));
template <class T>
int slot_of()
{
    static const int id = new_slot();
    return id;
}
}  // namespace detail

// The per-instance state of type T in the selected instance, value-initialised on first use.
template <class T>
T &state()
{
    const int id = detail::slot_of<T>();
    void *p = detail::slot(id);
    if (p == nullptr) {
        p = new T();
        detail::set_slot(id, p, [](void *q) { delete static_cast<T *>(q); });
    }
    return *static_cast<T *>(p);
}

Instance *new_instance();
void free_instance(Instance *inst);       // the default instance is never freed; a stale handle is ignored
Instance *select_instance(Instance *inst);  // nullptr or a freed handle: the default one; returns the previous
Instance *current_instance();

}  // namespace ah::sim
