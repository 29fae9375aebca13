/* instance_api.h — extern "C" surface of the host library's instances (hal/sim_instance.h):
 * one simulated board each (sim clock, I2C buses and faults, chip models, the flight
 * application and its parameter storage, the driver wrappers). Every other call of the
 * library acts on the selected instance; a process starts with a default one selected.
 * aerohook.sim.sitl reads this header itself (aerohook.fwlib.header_cdef): keep it plain C. */
#pragma once

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ah_sim_instance ah_sim_instance_t;

/* A new board, everything at power-on (nothing selected). */
ah_sim_instance_t *ah_sim_instance_new(void);
/* Frees a board and all it holds; the default one (or NULL) is never freed. When it was
 * selected, the default one is selected instead. */
void ah_sim_instance_free(ah_sim_instance_t *h);
/* Selects the board the next calls act on (NULL: the default one); returns the previous. */
ah_sim_instance_t *ah_sim_instance_select(ah_sim_instance_t *h);
ah_sim_instance_t *ah_sim_instance_current(void);

#ifdef __cplusplus
}
#endif
