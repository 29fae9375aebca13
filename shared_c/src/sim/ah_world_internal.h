/* ah_world_internal.h — shared by ah_world.c and ah_world_setup.c only. */
#ifndef AH_WORLD_INTERNAL_H
#define AH_WORLD_INTERNAL_H

#include "aerohook/ah_world.h"

/* The resting pallet's cuboid where it now stands (w->pallet.pos_W, yaw), no point
 * touching it yet; a disabled pallet gets a box that touches nothing. */
void ah_world_rest_pallet_box(ah_world_t *w);

#endif
