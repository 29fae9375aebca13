/* ah_world_internal.h — shared by ah_world.c, ah_world_kin.c and ah_world_setup.c only. */
#ifndef AH_WORLD_INTERNAL_H
#define AH_WORLD_INTERNAL_H

#include "aerohook/ah_world.h"
#include "ah_plant_internal.h"

/* The resting pallet's cuboid where it now stands (w->pallet.pos_W, yaw), no point
 * touching it yet; a disabled pallet gets a box that touches nothing. */
void ah_world_rest_pallet_box(ah_world_t *w);

/* Where every contact point is and how it moves at one state. */
typedef struct {
    ah_plant_pose_t pose; /* R(q) of the base, the joints' rotations (the dynamics reads them too) */
    double foot_W[AH_WORLD_NFEET * 3], foot_v_W[AH_WORLD_NFEET * 3];
    double hook_L0[3], Jt_hook_L0[6]; /* the hook in {B} and its translational Jacobian (theta) there */
    double hook_W[3], hook_v_W[3];
    int feet_clear; /* 1: no foot can touch anything here (ah_world_kinematics); foot_W, foot_v_W not set */
} ah_world_kin_t;

/* The kinematics k of every contact point at (xi, nu): AH_OK, or AH_ERR_NONFINITE /
 * AH_ERR_SINGULAR (a zero quaternion) as ah_dyn_pose. */
int ah_world_kinematics(const ah_world_t *w, const double xi[AH_NQ], const double nu[AH_NV], ah_world_kin_t *k);

#endif
