// instance_api.cpp — the extern "C" handles of hal/sim_instance.h.
#include "instance_api.h"

#include "../hal/sim_instance.h"

namespace {
ah::sim::Instance *inst(ah_sim_instance_t *h) { return reinterpret_cast<ah::sim::Instance *>(h); }
ah_sim_instance_t *handle(ah::sim::Instance *i) { return reinterpret_cast<ah_sim_instance_t *>(i); }
}  // namespace

extern "C" {

ah_sim_instance_t *ah_sim_instance_new(void) { return handle(ah::sim::new_instance()); }
void ah_sim_instance_free(ah_sim_instance_t *h) { ah::sim::free_instance(inst(h)); }
ah_sim_instance_t *ah_sim_instance_select(ah_sim_instance_t *h) { return handle(ah::sim::select_instance(inst(h))); }
ah_sim_instance_t *ah_sim_instance_current(void) { return handle(ah::sim::current_instance()); }

}  // extern "C"
