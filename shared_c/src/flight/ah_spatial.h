/* ah_spatial.h — internal (not a public header): spatial-vector helpers shared by
 * ah_aba.c, ah_rnea.c and ah_crba.c.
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

/* Per-call configuration: base attitude and the two joint poses. */
typedef struct {
    double R[9];                  /* base rotation body -> world, R(q) of the normalized q */
    double Rj[AH_NUM_JOINTS * 9]; /* child axes in the parent: R_fix Rot_z(theta) */
    double pj[AH_NUM_JOINTS * 3]; /* child origin in the parent */
} ah_dyn_pose_t;

/* Checks xi for finiteness, normalizes q and fills the poses. */
int ah_dyn_pose(const ah_dyn_model_t *m, const double xi[9], ah_dyn_pose_t *ps);

/* Spatial inertia of body k as a 6x6 row-major matrix (linear first). */
void ah_dyn_body_inertia6(const ah_dyn_model_t *m, int k, double I[36]);
/* f = I_k v for the rigid body k (no 6x6 matrix needed). */
void ah_dyn_body_apply(const ah_dyn_model_t *m, int k, const double v[6], double f[6]);
/* c = X m: motion from the parent to the child frame of pose (R, p). */
void ah_dyn_motion_to_child(const double R[9], const double p[3], const double mp[6], double mc[6]);
/* fp += X^T fc: force from the child to the parent frame. */
void ah_dyn_force_to_parent_add(const double R[9], const double p[3], const double fc[6], double fp[6]);
/* Ip += X^T Ic X for a symmetric 6x6 Ic given in the child frame. */
void ah_dyn_inertia_to_parent_add(const double R[9], const double p[3], const double Ic[36], double Ip[36]);
/* Rigid-body inertia (mass m, first moment h = m c, rotational inertia I_o about the
 * frame origin) of a child, carried into the parent frame and added to (mp, hp, Ip):
 * h' = R h, I' = R I_o R^T + 2 (h'.p) 1 - (h' p^T + p h'^T) + m (|p|^2 1 - p p^T),
 * hp += h' + m p, mp += m. Exactly X^T I X for rigid inertias, at a fraction of the
 * 6x6 congruence's cost (the composite inertias of the CRBA stay rigid). */
void ah_dyn_rigid_to_parent_add(const double R[9], const double p[3], double m, const double h[3], const double I[9],
                                double *mp, double hp[3], double Ip[9]);
/* out = v x* f (spatial force cross product), out may not alias. */
void ah_dyn_cross_force(const double v[6], const double f[6], double out[6]);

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
