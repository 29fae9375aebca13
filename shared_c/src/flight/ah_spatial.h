/* ah_spatial.h — internal (not a public header): what the single-state entries of
 * ah_aba.c, ah_rnea.c, ah_crba.c and ah_dyn_batch.c share besides the inline kernels
 * of ah_dyn_kernels.h.
 *
 * Spatial vectors are 6 doubles, LINEAR FIRST (as in Pinocchio): a motion is
 * [v (velocity of the frame origin); omega], a force is [f; n (moment about the
 * frame origin)], all in the coordinates of the body's own frame. A joint's pose is
 * (R, p): the child frame's axes and origin in the parent frame, so the motion
 * transform parent -> child is  omega_c = R^T omega,  v_c = R^T (v + omega x p)
 * and its dual, child -> parent for forces, is  f = R f_c,  n = R n_c + p x f.
 * Revolute joints turn about z of the child frame: S = e_6.
 *
 * Dependencies: the Makefile lists the headers in shared_c/src among the C builds' inputs, but
 * setuptools (make ext) recompiles only changed .c files: after editing this header
 * alone, touch the .c files that include it. */
#ifndef AH_SPATIAL_H
#define AH_SPATIAL_H

#include "aerohook/ah_dynamics.h"

/* The per-state poses of a single call: checks xi (AH_ERR_NONFINITE, AH_ERR_SINGULAR
 * for |q|^2 < 1e-24, as ah_quat_normalize), then the base rotation R(q / |q|) and the
 * joint rotations R_fix Rot_z(theta_k) (ah_dyn_lane.h; libm's sin and cos past
 * AH_LANE_TRIG_MAX). */
int ah_dyn_pose(const ah_dyn_model_t *m, const double xi[9], double R[9], double Rj[18]);

/* A recursion's result out (8 values) into dst when all are finite: AH_OK, else
 * AH_ERR_NONFINITE with dst untouched. */
int ah_dyn_store8(const double out[8], double dst[8]);

/* The model-based recursions with two 8-vector inputs (ah_aba_md, ah_rnea_md), and
 * their vehicle-level entry: the model built from p, then fn. */
typedef int (*ah_dyn3_md_fn)(const ah_dyn_model_t *m, const double xi[9], const double a[8], const double b[8],
                             double out[8]);
int ah_dyn3_from_vehicle(ah_dyn3_md_fn fn, const ah_vehicle_t *p, const double xi[9], const double a[8],
                         const double b[8], double out[8]);

#endif /* AH_SPATIAL_H */
