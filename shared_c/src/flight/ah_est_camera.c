/* ah_est_camera.c — camera pose measurement model (thesis eqs 5.28-5.29 with the
 * fixed camera transform of section 5.1).
 *
 * The camera reports its own pose in {W} (p_WC, q_WC), age seconds after the
 * frame was taken. Attitude: the measured body attitude q_Bm = q_WC (x) q_BC^-1 is
 * turned into the measured attitude error dtheta_m = GRP(q_hat^-1 (x) q_Bm)
 * (eqs 5.28-5.29), whose prediction for sigma point i is its attitude error
 * itself (eq 5.37). Position: h_i = p_i + R(q_i) r_BC, the lever arm making this
 * part genuinely nonlinear, so the update runs through the unscented transform.
 * Latency compensation (optional): the position is predicted at the capture time
 * as p_i - v_i age (+ lever arm), and the measured attitude is carried forward to
 * now with the last bias-corrected rate, q_Bm (x) dq(omega_hat age). */
#include "ah_est_internal.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

int ah_est_update_camera(ah_est_t *e, const ah_est_params_t *p, const double p_WC[3], const double q_WC[4], double age)
{
    double qc[4], qbc_conj[4], qbm[4], qhc[4], dq[4], z[6], r[6], zsig[AH_EST_NSIG * 6], nq;
    int i, k, st;
    if (!e || !p || !p_WC || !q_WC) return AH_ERR_ARG;
    if (!ah_all_finite(p_WC, 3) || !ah_all_finite(q_WC, 4) || !isfinite(age))
        return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_NONFINITE);
    nq = sqrt(q_WC[0] * q_WC[0] + q_WC[1] * q_WC[1] + q_WC[2] * q_WC[2] + q_WC[3] * q_WC[3]);
    if (fabs(p_WC[0]) > p->pos_max || fabs(p_WC[1]) > p->pos_max || fabs(p_WC[2]) > p->pos_max ||
        fabs(nq - 1.0) > 0.05 || age < 0.0 || age > p->cam_max_age)
        return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_RANGE);
    for (i = 0; i < 4; ++i) qc[i] = q_WC[i] / nq;

    ah_quat_conj(p->camera_q_BC, qbc_conj);
    ah_quat_mul(qc, qbc_conj, qbm);
    if (p->cam_latency_comp && age > 0.0) ah_quat_propagate(qbm, e->omega_hat, age, qbm);
    /* eqs 5.28-5.29, shortest rotation (w >= 0) */
    ah_quat_conj(e->q, qhc);
    ah_quat_mul(qhc, qbm, dq);
    if (dq[0] < 0.0)
        for (i = 0; i < 4; ++i) dq[i] = -dq[i];
    st = ah_grp_from_quat(dq, p->grp_a, p->grp_f, z + 3);
    if (st != AH_OK) return ah_est_reject_input(e, AH_EST_CAMERA, st);
    for (k = 0; k < 3; ++k) {
        z[k] = p_WC[k];
        r[k] = p->cam_pos_sigma * p->cam_pos_sigma;
        r[3 + k] = p->cam_att_sigma * p->cam_att_sigma;
    }

    st = ah_est_sigma(e, p);
    if (st != AH_OK) return st;
    for (i = 0; i < AH_EST_NSIG; ++i) {
        const double *c = e->chi + i * AH_EST_N;
        double *zi = zsig + 6 * i, lever[3];
        ah_quat_rotate(e->qsig + 4 * i, p->camera_pos_B, lever);
        for (k = 0; k < 3; ++k) {
            zi[k] = c[AH_EST_POS + k] + lever[k];
            if (p->cam_latency_comp) zi[k] -= c[AH_EST_VEL + k] * age;
            zi[3 + k] = c[AH_EST_ATT + k]; /* eq 5.37 */
        }
    }
    st = ah_est_ut_update(e, p, 6, zsig, z, r, p->gate_camera, AH_EST_CAMERA);
    if (st == AH_EST_GATED) {
        /* one bad frame is the camera's fault; a long run of them means the filter
         * is confidently wrong (a gate can lock a diverged filter out forever) */
        if (p->cam_relock_frames > 0 && ++e->cam_gated_run >= p->cam_relock_frames) {
            for (k = 0; k < 3; ++k) {
                e->P[(AH_EST_ATT + k) * (AH_EST_N + 1)] += p->relock_sigma[0] * p->relock_sigma[0];
                e->P[(AH_EST_POS + k) * (AH_EST_N + 1)] += p->relock_sigma[1] * p->relock_sigma[1];
                e->P[(AH_EST_VEL + k) * (AH_EST_N + 1)] += p->relock_sigma[2] * p->relock_sigma[2];
            }
            e->cam_gated_run = 0;
            e->faults |= AH_EST_FAULT_CAM_RELOCK;
        }
    } else if (st == AH_OK) {
        e->cam_gated_run = 0;
        e->camera_time = e->time;
    }
    return st;
}

int ah_est_update_body_pose(ah_est_t *e, const ah_est_params_t *p, const double p_W[3], const double q_WB[4], double age)
{
    double p_WC[3], q_WC[4], lever[3];
    int i;
    if (!e || !p || !p_W || !q_WB) return AH_ERR_ARG;
    if (!ah_all_finite(p_W, 3) || !ah_all_finite(q_WB, 4) || !isfinite(age))
        return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_NONFINITE);
    ah_quat_rotate(q_WB, p->camera_pos_B, lever);
    for (i = 0; i < 3; ++i) p_WC[i] = p_W[i] + lever[i];
    ah_quat_mul(q_WB, p->camera_q_BC, q_WC);
    return ah_est_update_camera(e, p, p_WC, q_WC, age);
}
