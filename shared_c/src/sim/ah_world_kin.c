/* ah_world_kin.c — where the world's contact points are and how they move at one
 * state: the feet on the base, the hook at the end of the arm (see ah_world.h; the
 * forces are ah_world.c's). */
#include "ah_world_internal.h"

#include "aerohook/ah_math.h"
#include "../flight/ah_dyn_lane.h"
#include "../flight/ah_spatial.h"

#include <math.h>

/* The hook's part of the forward kinematics (the contact forces need nothing else of
 * it) on the state's poses (ah_dyn_pose): {L1} in {L0} is (R1, p1), {L2} in {L1} is
 * (R12, p2) (eq 3.32) and the hook sits at h in {L2}, so
 *   hook_L0 = p1 + R1 (p2 + R12 h);
 * joint k turns about z of {Lk} (column 2 of its fixed rotation, which its own angle
 * leaves alone), whose origin lies on the axis: J_t column k = z_k x (hook - origin_k)
 * (eqs 3.34, 3.36). */
static void hook_kinematics(const ah_dyn_model_t *m, ah_world_kin_t *k)
{
    const double *R1 = k->pose.Rj, *R12 = k->pose.Rj + 9, *p1 = m->joint_p, *p2 = m->joint_p + 3, *F = m->joint_R;
    const double z1[3] = {F[2], F[5], F[8]}, z2_1[3] = {F[11], F[14], F[17]};
    double h1[3], u[3], v[3], d2[3], z2[3], c1[3], c2[3];
    int i;
    ah_lane_mulv(R12, m->hook_p, h1); /* the hook from {L2}'s origin, in {L1} axes */
    u[0] = h1[0] + p2[0];
    u[1] = h1[1] + p2[1];
    u[2] = h1[2] + p2[2];             /* the hook in {L1} */
    ah_lane_mulv(R1, u, v);           /* hook - origin_1, in {L0} axes */
    ah_lane_mulv(R1, h1, d2);         /* hook - origin_2 */
    ah_lane_mulv(R1, z2_1, z2);
    ah_lane_cross(z1, v, c1);
    ah_lane_cross(z2, d2, c2);
    for (i = 0; i < 3; ++i) {
        k->hook_L0[i] = p1[i] + v[i];
        k->Jt_hook_L0[2 * i] = c1[i];
        k->Jt_hook_L0[2 * i + 1] = c2[i];
    }
}

/* 1 when no foot can touch the ground or the resting pallet's body with the base at
 * r_W: a foot lies within |f_B|_1 >= |R f_B| of the base origin, so with the base
 * higher than that (and a micrometre for rounding) above the highest surface, every
 * foot's contact force is zero (ah_contact_force, ah_contact_box_force) and their
 * contact states are out of contact after the step. The test is on the largest
 * |f_B|_1 of the feet, summed in the same order as before, so it decides alike. */
static int feet_clear(const ah_world_t *w, const double r_W[3])
{
    const double *fb = w->wp.feet_B;
    double reach = 0.0, top = w->wp.ground_z;
    int i;
    for (i = 0; i < AH_WORLD_NFEET; ++i, fb += 3) {
        double n1 = fabs(fb[0]) + fabs(fb[1]) + fabs(fb[2]);
        reach = n1 > reach ? n1 : reach;
    }
    if (w->wp.pallet_enabled && !w->pallet.carried && w->pallet_box.center_W[2] + w->pallet_box.half[2] > top)
        top = w->pallet_box.center_W[2] + w->pallet_box.half[2];
    return r_W[2] - reach - 1e-6 > top;
}

int ah_world_kinematics(const ah_world_t *w, const double xi[AH_NQ], const double nu[AH_NV], ah_world_kin_t *k)
{
    const double *R = k->pose.R, *om = nu + 3;
    double rel[3], wxr[3], tmp[3];
    int i, j, st = ah_dyn_pose(&w->model_free, xi, k->pose.R, k->pose.Rj); /* the loaded model: same joints */
    if (st != AH_OK) return st;
    hook_kinematics(&w->model_free, k);
    k->feet_clear = feet_clear(w, xi);
    if (!k->feet_clear)
        for (i = 0; i < AH_WORLD_NFEET; ++i) {
            const double *fb = w->wp.feet_B + 3 * i;
            ah_lane_mulv(R, fb, rel);
            ah_lane_cross(om, fb, wxr);
            ah_lane_mulv(R, wxr, tmp);
            for (j = 0; j < 3; ++j) {
                k->foot_W[3 * i + j] = xi[j] + rel[j];
                k->foot_v_W[3 * i + j] = nu[j] + tmp[j];
            }
        }
    /* hook: r + R hook_L0 (eq 3.18), velocity v_W + R (omega x r_hook + J_hook theta_dot) */
    ah_lane_mulv(R, k->hook_L0, rel);
    ah_lane_cross(om, k->hook_L0, wxr);
    for (j = 0; j < 3; ++j) wxr[j] += k->Jt_hook_L0[2 * j] * nu[6] + k->Jt_hook_L0[2 * j + 1] * nu[7];
    ah_lane_mulv(R, wxr, tmp);
    for (j = 0; j < 3; ++j) {
        k->hook_W[j] = xi[j] + rel[j];
        k->hook_v_W[j] = nu[j] + tmp[j];
    }
    return isfinite(k->hook_W[0]) && isfinite(k->hook_W[1]) && isfinite(k->hook_W[2]) ? AH_OK : AH_ERR_NONFINITE;
}
