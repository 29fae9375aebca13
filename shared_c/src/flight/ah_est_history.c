/* ah_est_history.c — the IMU-rate motion history and the camera update at the
 * exposure time (see ah_est_history.h for the map it implements). */
#include "aerohook/ah_est_history.h"

#include <math.h>
#include <string.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"
#include "ah_est_internal.h"

static void open_clear(ah_est_hist_t *h)
{
    h->o_dt = h->o_tint = 0.0;
    h->o_dv[0] = h->o_dv[1] = h->o_dv[2] = 0.0;
    h->o_dint[0] = h->o_dint[1] = h->o_dint[2] = 0.0;
    h->o_dq[0] = 1.0;
    h->o_dq[1] = h->o_dq[2] = h->o_dq[3] = 0.0;
}

void ah_est_hist_init(ah_est_hist_t *h, double entry_dt)
{
    if (!h) return;
    memset(h, 0, sizeof(*h));
    h->entry_dt = entry_dt > 0.0 ? entry_dt : 0.002;
    h->newest = AH_EST_HIST_LEN - 1;
    open_clear(h);
}

/* One accepted step into the open entry: the step comes after every step already in
 * it, so each of their inner sums gains dv: dint += (dt_entry + dt) dv. */
static void record(ah_est_hist_t *h, double dt, const double dv[3], const double dq[4])
{
    double qn[4];
    int k;
    for (k = 0; k < 3; ++k) {
        h->o_dint[k] += (h->o_dt + dt) * dv[k];
        h->o_dv[k] += dv[k];
    }
    h->o_tint += (h->o_dt + dt) * dt;
    h->o_dt += dt;
    ah_quat_mul(h->o_dq, dq, qn);
    (void)ah_quat_normalize(qn);
    for (k = 0; k < 4; ++k) h->o_dq[k] = qn[k];
    if (h->o_dt >= h->entry_dt * (1.0 - 1e-9)) {
        ah_est_hist_entry_t *en;
        h->newest = (h->newest + 1) % AH_EST_HIST_LEN;
        en = &h->ring[h->newest];
        en->dt = (float)h->o_dt;
        en->tint = (float)h->o_tint;
        for (k = 0; k < 3; ++k) {
            en->dv[k] = (float)h->o_dv[k];
            en->dint[k] = (float)h->o_dint[k];
        }
        for (k = 0; k < 4; ++k) en->dq[k] = (float)h->o_dq[k];
        if (h->count < AH_EST_HIST_LEN) h->count++;
        open_clear(h);
    }
}

int ah_est_time_update_hist(ah_est_t *e, const ah_est_params_t *p, ah_est_hist_t *h)
{
    double v0[3], q0[4], qc[4], dq[4], dv[3], dt;
    int k, st;
    if (!e || !p || !h) return AH_ERR_ARG;
    if (e->acc.n == 0) return AH_OK;
    dt = e->acc.T;
    for (k = 0; k < 3; ++k) v0[k] = e->x[AH_EST_VEL + k];
    for (k = 0; k < 4; ++k) q0[k] = e->q[k];
    st = ah_est_time_update(e, p);
    if (st != AH_OK) return st;
    /* what this step added: dv = the UT mean of eq 5.34d, dq = q_before^-1 (x) q_after */
    for (k = 0; k < 3; ++k) dv[k] = e->x[AH_EST_VEL + k] - v0[k];
    ah_quat_conj(q0, qc);
    ah_quat_mul(qc, e->q, dq);
    record(h, dt, dv, dq);
    return AH_OK;
}

int ah_est_predict_hist(ah_est_t *e, const ah_est_params_t *p, ah_est_hist_t *h, const double gyro_B[3],
                        const double accel_B[3], double dt)
{
    int st;
    if (!e || !p || !h) return AH_ERR_ARG;
    st = ah_est_imu_add(e, p, gyro_B, accel_B, dt);
    if (st != AH_OK) return st;
    return ah_est_time_update_hist(e, p, h);
}

double ah_est_hist_span(const ah_est_hist_t *h)
{
    double s;
    int i, j;
    if (!h) return 0.0;
    s = h->o_dt;
    for (i = 0, j = h->newest; i < h->count; ++i, j = (j + AH_EST_HIST_LEN - 1) % AH_EST_HIST_LEN) s += h->ring[j].dt;
    return s;
}

/* Fold one entry (newest first) into the map: the part after the exposure is the
 * fraction f of it (f < 1 for the entry the exposure falls in: its increments are
 * taken as spread evenly over it, which the 2 ms entries make exact to micrometres). */
static void fold(double f, double dt, const double dv[3], const double dint[3], double tint, const double dq[4],
                 double cum[3], double *cum_t, double D[3], double *Tint, double Dq[4])
{
    double q[4], qn[4];
    int k;
    for (k = 0; k < 3; ++k) {
        D[k] += f * dt * cum[k] + f * f * dint[k];
        cum[k] += f * dv[k];
    }
    *Tint += f * dt * *cum_t + f * f * tint;
    *cum_t += f * dt;
    if (f < 1.0) {
        double rv[3];
        ah_quat_to_rotvec(dq, rv);
        for (k = 0; k < 3; ++k) rv[k] *= f;
        ah_quat_from_rotvec(rv, q);
    } else {
        for (k = 0; k < 4; ++k) q[k] = dq[k];
    }
    /* the later part of an entry is its end: Dq = dq_tail (x) Dq */
    ah_quat_mul(q, Dq, qn);
    for (k = 0; k < 4; ++k) Dq[k] = qn[k];
}

int ah_est_hist_back(const ah_est_hist_t *h, double T, double D[3], double Dq[4], double *Tint)
{
    double cum[3] = {0.0, 0.0, 0.0}, cum_t = 0.0, left = T, dv[3], dint[3], dq[4];
    int i, j, k;
    if (!h || !D || !Dq || !Tint || !(T >= 0.0)) return AH_ERR_ARG;
    D[0] = D[1] = D[2] = 0.0;
    *Tint = 0.0;
    Dq[0] = 1.0;
    Dq[1] = Dq[2] = Dq[3] = 0.0;
    if (left <= 0.0) return AH_OK;
    if (h->o_dt > 0.0) {
        const double f = left >= h->o_dt ? 1.0 : left / h->o_dt;
        fold(f, h->o_dt, h->o_dv, h->o_dint, h->o_tint, h->o_dq, cum, &cum_t, D, Tint, Dq);
        left -= f * h->o_dt;
    }
    for (i = 0, j = h->newest; i < h->count && left > 1e-12; ++i, j = (j + AH_EST_HIST_LEN - 1) % AH_EST_HIST_LEN) {
        const ah_est_hist_entry_t *en = &h->ring[j];
        double f;
        if (!(en->dt > 0.0f)) continue;
        f = left >= en->dt ? 1.0 : left / en->dt;
        for (k = 0; k < 3; ++k) {
            dv[k] = en->dv[k];
            dint[k] = en->dint[k];
        }
        for (k = 0; k < 4; ++k) dq[k] = en->dq[k];
        fold(f, en->dt, dv, dint, en->tint, dq, cum, &cum_t, D, Tint, Dq);
        left -= f * en->dt;
    }
    (void)ah_quat_normalize(Dq);
    return left > 1e-6 ? AH_EST_LATE : AH_OK;
}

int ah_est_update_camera_at(ah_est_t *e, const ah_est_params_t *p, ah_est_hist_t *h, const double p_WC[3],
                            const double q_WC[4], double age)
{
    ah_est_cam_delay_t d;
    int st;
    if (!e || !p || !h || !p_WC || !q_WC) return AH_ERR_ARG;
    st = ah_est_camera_check(e, p, p_WC, q_WC, age);
    if (st != AH_OK) return st;
    if (age < 0.0) {
        /* the frame's stamp is after the newest IMU sample: within one step it is "now" */
        if (age < -p->dt_max || age < -2.0 * h->entry_dt) {
            h->early++;
            return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_RANGE);
        }
        age = 0.0;
    }
    d.exact = 1;
    d.T = age;
    st = age > p->cam_max_age ? AH_EST_LATE : ah_est_hist_back(h, age, d.D, d.Dq, &d.Tint);
    if (st != AH_OK) {
        h->late++;
        e->stats[AH_EST_CAMERA].invalid++;
        e->faults |= AH_EST_FAULT_MEAS_INPUT;
        return AH_EST_LATE;
    }
    st = ah_est_camera_fuse(e, p, p_WC, q_WC, &d);
    if (st == AH_OK) h->fused++;
    return st;
}

int ah_est_update_body_pose_at(ah_est_t *e, const ah_est_params_t *p, ah_est_hist_t *h, const double p_W[3],
                               const double q_WB[4], double age)
{
    double p_WC[3], q_WC[4];
    if (!e || !p || !h || !p_W || !q_WB) return AH_ERR_ARG;
    if (!ah_all_finite(p_W, 3) || !ah_all_finite(q_WB, 4) || !isfinite(age))
        return ah_est_reject_input(e, AH_EST_CAMERA, AH_ERR_NONFINITE);
    /* the lever arm is taken at the measured attitude: it is the camera's own pose */
    ah_est_body_to_camera(p, p_W, q_WB, p_WC, q_WC);
    return ah_est_update_camera_at(e, p, h, p_WC, q_WC, age);
}
