/* ah_est_camera.c — camera pose measurement model (thesis eqs 5.28-5.29 with the
 * fixed camera transform of section 5.1).
 *
 * The camera reports its own pose in {W} (p_WC, q_WC), age seconds after the
 * frame was taken. Attitude: the measured body attitude q_Bm = q_WC (x) q_BC^-1 is
 * turned into the measured attitude error dtheta_m = GRP(q_hat^-1 (x) q_Bm)
 * (eqs 5.28-5.29), whose prediction for sigma point i is its attitude error
 * itself (eq 5.37). Position: h_i = p_i + R(q_i) r_BC, the lever arm making this
 * part genuinely nonlinear, so the update runs through the unscented transform.
 *
 * Where the frame was taken: ah_est_update_camera predicts it to first order
 * (optional): p_i - v_i age, the measured attitude carried forward with the last
 * bias-corrected rate. ah_est_update_camera_at (ah_est_history.c) passes the exact
 * backward map of the recorded IMU history instead (see ah_est_history.h), with the
 * terms through which the velocity, the attitude and both biases of each sigma point
 * act over the delay. */
#include "ah_est_internal.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

/* The frame depends on attitude, b_g, b_a, v and p: the leading 15 rows of the square
 * root (ah_est.h's order puts the joints last). L being lower triangular, the sigma
 * points of its last 4 columns move the joints alone and repeat the centre's
 * prediction exactly, coupled or not, so 31 of the 39 points are evaluated. */
#define CAM_COLS 15

/* chi-square 99.9 % quantile, 3 degrees of freedom: the position part of a gated frame
 * is judged on its own before a relock re-opens it */
#define GATE_POS3 16.266

/* A relock trusts the camera over the filter, so the frames that ask for it must tell
 * one story: each gated frame's attitude innovation within RELOCK_AGREE_RAD of the one
 * before it (a filter gone wrong by a bias step is off by the same, slowly growing
 * rotation in every frame; 0.2 s between frames at 5 Hz and the drift of a 0.05 rad/s
 * bias step stay far inside it), RELOCK_AGREE_FRAMES of them running. A marker pose
 * taken for its mirror solution (the planar ambiguity: the marker's z axis flipped,
 * pi away) never agrees with its neighbours; fused ungated it would turn the estimate
 * upside down. */
#define RELOCK_AGREE_RAD 0.35
#define RELOCK_AGREE_FRAMES 3
/* ... and they are asked for by time as well as by count: cam_relock_frames at a slow
 * camera (10 frames are 2 s at 5 Hz) outlast cam_timeout, and a filter a few degrees off
 * in attitude dead-reckons its position away by g sin(err) t^2 / 2 (0.3 m in 1.2 s at
 * 3 deg) meanwhile. With no frame fused for this long (what cam_relock_frames take at
 * 30 Hz) since one was, the agreeing run alone relocks [s]. */
#define RELOCK_AFTER_S 0.35
/* ... but by time only from a drift: an innovation under this angle. A few mirror poses
 * in a row (10 % flips at 5 Hz make three running every few minutes) agree with each
 * other too, pi away from a filter that is right; they wait for the count. */
#define RELOCK_DRIFT_RAD 0.5

/* Whether this gated frame's attitude innovation dq agrees with the previous gated
 * frame's; keeps the run of agreeing frames and remembers dq for the next one. */
static int gated_frames_agree(ah_est_t *e, const double dq[4])
{
    double prev_conj[4], rel[4], half;
    int i;
    if (e->cam_agree_run > 0) {
        ah_quat_conj(e->cam_gated_dq, prev_conj);
        ah_quat_mul(prev_conj, dq, rel);
        half = fabs(rel[0]) > 1.0 ? 1.0 : fabs(rel[0]);
        e->cam_agree_run = 2.0 * acos(half) < RELOCK_AGREE_RAD ? e->cam_agree_run + 1 : 1;
    } else {
        e->cam_agree_run = 1;
    }
    for (i = 0; i < 4; ++i) e->cam_gated_dq[i] = dq[i];
    return e->cam_agree_run >= RELOCK_AGREE_FRAMES;
}

/* Relock (a long run of gated frames: the filter, not the camera, is presumed lost),
 * as a reset of the blocks that can be wrong rather than a blanket re-opening of P:
 * attitude, velocity and gyro bias (what a bias step or an IMU change corrupts) get
 * their relock variances and lose their correlations; the position keeps the
 * covariance it has unless the frame's position innovation fails its own gate, and
 * then it is re-opened only to the size of that innovation. The frame that triggered
 * the relock is then fused ungated in the same call, so the position confidence the
 * caller sees never blows up. y_pos: this frame's position innovation. */
static void relock(ah_est_t *e, const ah_est_params_t *p, const double y_pos[3])
{
    const double r = p->cam_pos_sigma * p->cam_pos_sigma;
    double nis_p = 0.0;
    int blocks[4] = {AH_EST_ATT, AH_EST_VEL, AH_EST_BG, -1}, nb = 3, b, i, k;
    double var[4] = {p->relock_sigma[0] * p->relock_sigma[0], p->relock_sigma[2] * p->relock_sigma[2],
                     p->relock_bias_sigma * p->relock_bias_sigma, 0.0};
    for (k = 0; k < 3; ++k) nis_p += y_pos[k] * y_pos[k] / (e->P[(AH_EST_POS + k) * (AH_EST_N + 1)] + r);
    if (nis_p > GATE_POS3) {
        blocks[nb] = AH_EST_POS;
        var[nb++] = -1.0; /* per axis, below */
    }
    for (b = 0; b < nb; ++b) {
        for (k = 0; k < 3; ++k) {
            const int s = blocks[b] + k;
            double v = var[b];
            if (v < 0.0) {
                const double need = y_pos[k] * y_pos[k] + (p->relock_sigma[1] * p->relock_sigma[1]);
                v = e->P[s * (AH_EST_N + 1)] > need ? e->P[s * (AH_EST_N + 1)] : need;
            } else if (e->P[s * (AH_EST_N + 1)] > v) {
                v = e->P[s * (AH_EST_N + 1)];
            }
            for (i = 0; i < AH_EST_N; ++i) e->P[s * AH_EST_N + i] = e->P[i * AH_EST_N + s] = 0.0;
            e->P[s * (AH_EST_N + 1)] = v;
        }
    }
    e->relocks++;
    e->faults |= AH_EST_FAULT_CAM_RELOCK;
}

int ah_est_camera_fuse(ah_est_t *e, const ah_est_params_t *p, const double p_WC[3], const double q_WC[4],
                       const ah_est_cam_delay_t *d)
{
    double qc[4], qbc_conj[4], qbm[4], qhc[4], dq[4], z[6], r[6], zsig[AH_EST_NSIG * 6], nq;
    double Dq_conj[4], Dsf[3] = {0.0, 0.0, 0.0}, Dg[3] = {0.0, 0.0, 0.0}, T = d->T;
    int i, k, st, pass;
    nq = sqrt(q_WC[0] * q_WC[0] + q_WC[1] * q_WC[1] + q_WC[2] * q_WC[2] + q_WC[3] * q_WC[3]);
    for (i = 0; i < 4; ++i) qc[i] = q_WC[i] / nq;

    ah_quat_conj(p->camera_q_BC, qbc_conj);
    ah_quat_mul(qc, qbc_conj, qbm);
    /* the measured attitude carried to now: q_Bm (x) Dq (the body rotation since) */
    if (d->exact) {
        ah_quat_mul(qbm, d->Dq, qbm);
        ah_quat_conj(d->Dq, Dq_conj);
    } else {
        if (T > 0.0) ah_quat_propagate(qbm, e->omega_hat, T, qbm);
        Dq_conj[0] = 1.0; /* first order: the lever arm at the current attitude */
        Dq_conj[1] = Dq_conj[2] = Dq_conj[3] = 0.0;
    }
    if (d->exact) {
        Dg[2] = -p->gravity * d->Tint; /* gravity's share of D: it does not turn with the attitude */
        for (k = 0; k < 3; ++k) Dsf[k] = d->D[k] - Dg[k];
    }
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

    for (pass = 0; pass < 2; ++pass) {
        st = ah_est_sigma_cols(e, p, CAM_COLS);
        if (st != AH_OK) return st;
        /* the points of the columns past the attitude's have the centre's attitude (q_i =
         * q_hat exactly): their lever arm and turned specific force are the centre's */
        double lever0[3] = {0.0, 0.0, 0.0}, dsf0[3] = {0.0, 0.0, 0.0}, sf_B[3];
        ah_quat_rotate_inv(e->q, Dsf, sf_B);
        for (i = 0; i < 1 + 2 * CAM_COLS; ++i) {
            const double *c = e->chi + i * AH_EST_N;
            const double *qi = e->qsig + 4 * i;
            const int own_att = i > 0 && (i - 1) % CAM_COLS < 3;
            double *zi = zsig + 6 * i, lever[3], qs[4], dsf[3] = {0.0, 0.0, 0.0};
            if (i == 0 || own_att) {
                /* the sigma point's attitude at the exposure, q_i (x) Dq^-1, carries the lever arm */
                if (d->exact) {
                    ah_quat_mul(qi, Dq_conj, qs);
                    ah_quat_rotate(qs, p->camera_pos_B, lever);
                    ah_quat_rotate(qi, sf_B, dsf);
                } else {
                    ah_quat_rotate(qi, p->camera_pos_B, lever);
                }
                if (i == 0)
                    for (k = 0; k < 3; ++k) {
                        lever0[k] = lever[k];
                        dsf0[k] = dsf[k];
                    }
            } else {
                for (k = 0; k < 3; ++k) {
                    lever[k] = lever0[k];
                    dsf[k] = dsf0[k];
                }
            }
            for (k = 0; k < 3; ++k) {
                zi[k] = c[AH_EST_POS + k] + lever[k] - c[AH_EST_VEL + k] * T;
                zi[3 + k] = c[AH_EST_ATT + k]; /* eq 5.37 */
            }
            if (d->exact) {
                /* p_s = p - v T + D: the specific-force share of D turns with the sigma
                 * point's attitude error (R(q_i) R(q)^T, the same at every step), an
                 * accelerometer-bias error acts as -R(q) db_a Tint; a gyro-bias error
                 * adds db_g T to the attitude error seen at the exposure */
                double dba[3], ba_w[3] = {0.0, 0.0, 0.0}, werr[3], dqi[4], dqe[4];
                for (k = 0; k < 3; ++k) dba[k] = c[AH_EST_BA + k] - e->x[AH_EST_BA + k];
                if (dba[0] != 0.0 || dba[1] != 0.0 || dba[2] != 0.0) ah_quat_rotate(e->q, dba, ba_w);
                for (k = 0; k < 3; ++k) zi[k] += Dg[k] + dsf[k] - ba_w[k] * d->Tint;
                for (k = 0; k < 3; ++k) werr[k] = c[AH_EST_BG + k] - e->x[AH_EST_BG + k];
                if (werr[0] != 0.0 || werr[1] != 0.0 || werr[2] != 0.0) {
                    ah_quat_from_grp(c + AH_EST_ATT, p->grp_a, p->grp_f, dqi);
                    ah_quat_propagate(dqi, werr, T, dqe);
                    if (dqe[0] < 0.0)
                        for (k = 0; k < 4; ++k) dqe[k] = -dqe[k];
                    ah_grp_from_quat(dqe, p->grp_a, p->grp_f, zi + 3);
                }
            }
        }
        st = ah_est_ut_update_lead(e, p, CAM_COLS, 6, zsig, z, r, pass == 0 ? p->gate_camera : HUGE_VAL,
                                   AH_EST_CAMERA);
        if (st != AH_EST_GATED) break;
        /* one bad frame is the camera's fault; a long run of them means the filter
         * is confidently wrong (a gate can lock a diverged filter out forever) */
        ++e->cam_gated_run;
        if (!(p->cam_relock_frames > 0 &&
              (e->cam_gated_run >= p->cam_relock_frames ||
               (e->camera_time > 0.0 && e->time - e->camera_time >= RELOCK_AFTER_S && 2.0 * acos(dq[0] > 1.0 ? 1.0 : dq[0]) < RELOCK_DRIFT_RAD)))) {
            (void)gated_frames_agree(e, dq);
            break;
        }
        if (!gated_frames_agree(e, dq)) break; /* not this frame: the run goes on */
        {
            double y_pos[3];
            for (k = 0; k < 3; ++k) y_pos[k] = z[k] - zsig[k]; /* sigma point 0 is the mean */
            relock(e, p, y_pos);
        }
        e->cam_gated_run = 0;
        e->cam_agree_run = 0;
    }
    if (st == AH_OK) {
        e->cam_gated_run = 0;
        e->cam_agree_run = 0;
        e->camera_time = e->time;
    }
    return st;
}

int ah_est_camera_check(ah_est_t *e, const ah_est_params_t *p, const double p_WC[3], const double q_WC[4], double age)
{
    double nq;
    if (!ah_all_finite(p_WC, 3) || !ah_all_finite(q_WC, 4) || !isfinite(age))
        return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_NONFINITE);
    nq = sqrt(q_WC[0] * q_WC[0] + q_WC[1] * q_WC[1] + q_WC[2] * q_WC[2] + q_WC[3] * q_WC[3]);
    if (fabs(p_WC[0]) > p->pos_max || fabs(p_WC[1]) > p->pos_max || fabs(p_WC[2]) > p->pos_max ||
        fabs(nq - 1.0) > 0.05)
        return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_RANGE);
    return AH_OK;
}

int ah_est_update_camera(ah_est_t *e, const ah_est_params_t *p, const double p_WC[3], const double q_WC[4], double age)
{
    ah_est_cam_delay_t d;
    int st;
    if (!e || !p || !p_WC || !q_WC) return AH_ERR_ARG;
    st = ah_est_camera_check(e, p, p_WC, q_WC, age);
    if (st != AH_OK) return st;
    if (age < 0.0 || age > p->cam_max_age) return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_RANGE);
    /* first order: p_i - v_i age, the measurement carried forward with the last rate */
    d.exact = 0;
    d.T = p->cam_latency_comp ? age : 0.0;
    d.D[0] = d.D[1] = d.D[2] = 0.0;
    d.Tint = 0.0;
    d.Dq[0] = 1.0;
    d.Dq[1] = d.Dq[2] = d.Dq[3] = 0.0;
    return ah_est_camera_fuse(e, p, p_WC, q_WC, &d);
}

int ah_est_update_body_pose(ah_est_t *e, const ah_est_params_t *p, const double p_W[3], const double q_WB[4], double age)
{
    double p_WC[3], q_WC[4];
    if (!e || !p || !p_W || !q_WB) return AH_ERR_ARG;
    if (!ah_all_finite(p_W, 3) || !ah_all_finite(q_WB, 4) || !isfinite(age))
        return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_NONFINITE);
    ah_est_body_to_camera(p, p_W, q_WB, p_WC, q_WC);
    return ah_est_update_camera(e, p, p_WC, q_WC, age);
}

void ah_est_body_to_camera(const ah_est_params_t *p, const double p_W[3], const double q_WB[4], double p_WC[3],
                           double q_WC[4])
{
    double lever[3];
    int i;
    ah_quat_rotate(q_WB, p->camera_pos_B, lever);
    for (i = 0; i < 3; ++i) p_WC[i] = p_W[i] + lever[i];
    ah_quat_mul(q_WB, p->camera_q_BC, q_WC);
}
