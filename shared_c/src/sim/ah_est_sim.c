/* ah_est_sim.c — sensor models + estimator along a truth trajectory (ah_est_sim.h). */
#include "aerohook/ah_est_sim.h"

#include <math.h>
#include <string.h>

void ah_sim_default(const ah_vehicle_t *v, double dt, ah_sim_t *s)
{
    memset(s, 0, sizeof(*s));
    ah_sens_default_imu(v, &s->imu);
    ah_sens_default_enc(v, &s->enc);
    ah_sens_default_baro(&s->baro);
    ah_sens_default_mag(&s->mag);
    ah_sens_default_cam(v, &s->cam);
    s->dt = dt;
}

static void truth_state(const ah_sim_t *s, const double *t, double x[AH_EST_N])
{
    int i;
    for (i = 0; i < 3; ++i) {
        x[AH_EST_ATT + i] = 0.0;
        x[AH_EST_POS + i] = t[i];
        x[AH_EST_VEL + i] = t[7 + i];
        x[AH_EST_BA + i] = s->imu_state.b_a[i];
        x[AH_EST_BG + i] = s->imu_state.b_g[i];
    }
    for (i = 0; i < 2; ++i) {
        x[AH_EST_TH + i] = t[10 + i];
        x[AH_EST_THD + i] = t[12 + i];
    }
}

static int cam_event(int st)
{
    if (st == AH_OK) return AH_SIM_EV_CAM_ACCEPTED;
    if (st == AH_EST_GATED) return AH_SIM_EV_CAM_GATED;
    return AH_SIM_EV_CAM_INVALID;
}

int ah_sim_run(ah_sim_t *s, ah_est_t *e, const ah_est_params_t *p, ah_rng_t *r, const double *truth,
               const uint8_t *sched, int n, int rec_every, double *err, double *nees, int32_t *events)
{
    int k, i, nrec = 0;
    if (!s || !e || !p || !r || !truth || !sched || n < 2 || rec_every < 1 || !(s->dt > 0.0)) return AH_ERR_ARG;
    if (events) memset(events, 0, sizeof(int32_t) * (size_t)n);
    for (k = 0; k + 1 < n; ++k) {
        const double *t0 = truth + (size_t)k * AH_SIM_TRUTH_COLS;
        const double *t1 = truth + (size_t)(k + 1) * AH_SIM_TRUTH_COLS;
        double gyro[3], accel[3];
        int ev = 0, st, j = k + 1;

        /* ---- IMU and time update */
        ah_sens_imu(&s->imu, &s->imu_state, r, t0 + 14, t0 + 17, s->dt, gyro, accel);
        if (sched[k] & AH_SIM_NAN_GYRO) gyro[0] = NAN;
        if (sched[k] & AH_SIM_STUCK_ACCEL) {
            for (i = 0; i < 3; ++i) accel[i] = s->accel_hold[i];
        } else {
            for (i = 0; i < 3; ++i) s->accel_hold[i] = accel[i];
        }
        s->dt_pending += s->dt;
        if (s->dt_pending > p->dt_max) s->dt_pending = p->dt_max;
        if (e->acc.n > 0 && e->acc.T + s->dt_pending > p->dt_max) (void)ah_est_time_update(e, p);
        st = ah_est_imu_add(e, p, gyro, accel, s->dt_pending);
        if (st == AH_OK) s->dt_pending = 0.0;
        else ev |= AH_SIM_EV_IMU_REJECTED;
        /* the time update every predict_div samples, as the flight application runs it */
        if (e->acc.n >= (p->predict_div > 1 ? p->predict_div : 1)) (void)ah_est_time_update(e, p);
        if (e->accel_stuck) ev |= AH_SIM_EV_ACCEL_STUCK;

        /* ---- measurements at t_{k+1} */
        if (sched[j] & AH_SIM_ENC) {
            double th[2], thd[2];
            ah_sens_encoders(&s->enc, r, t1 + 10, t1 + 12, th, thd);
            if (ah_est_update_encoders(e, p, th, thd) == AH_EST_GATED) ev |= AH_SIM_EV_MEAS_GATED;
        }
        if (sched[j] & AH_SIM_BARO) {
            double alt = ah_sens_baro(&s->baro, &s->baro_drift, r, t1[2], s->dt);
            if (ah_est_update_baro(e, p, alt) == AH_EST_GATED) ev |= AH_SIM_EV_MEAS_GATED;
        }
        if (sched[j] & AH_SIM_MAG) {
            double m[3];
            ah_sens_mag(&s->mag, r, t1 + 3, m);
            if (ah_est_update_mag(e, p, m) == AH_EST_GATED) ev |= AH_SIM_EV_MEAS_GATED;
        }
        if ((sched[j] & AH_SIM_CAM) && s->queue_len < AH_SIM_QUEUE) {
            int q = s->queue_len, code;
            code = ah_sens_camera(&s->cam, r, t1, t1 + 3, s->queue_p + 3 * q, s->queue_q + 4 * q);
            if (code == AH_CAM_DROPPED) {
                ev |= AH_SIM_EV_CAM_DROPPED;
            } else {
                if (sched[j] & AH_SIM_CAM_OFFSET)
                    for (i = 0; i < 3; ++i) s->queue_p[3 * q + i] += s->cam_offset[i];
                s->queue_step[q] = j + s->cam_latency_steps;
                s->queue_code[q] = code;
                s->queue_len++;
            }
        }
        /* deliver frames whose latency has elapsed (oldest first) */
        while (s->queue_len > 0 && s->queue_step[0] <= j) {
            double age = (double)s->cam_latency_steps * s->dt - e->acc.T; /* from the estimate's time */
            if (age < 0.0) age = 0.0; /* exposed after the estimate's newest sample: within a step, now */
            st = ah_est_update_camera(e, p, s->queue_p, s->queue_q, age);
            ev |= cam_event(st);
            if (s->queue_code[0] == AH_CAM_FLIPPED) ev |= AH_SIM_EV_CAM_FLIPPED;
            for (i = 1; i < s->queue_len; ++i) {
                s->queue_step[i - 1] = s->queue_step[i];
                s->queue_code[i - 1] = s->queue_code[i];
                memcpy(s->queue_p + 3 * (i - 1), s->queue_p + 3 * i, 3 * sizeof(double));
                memcpy(s->queue_q + 4 * (i - 1), s->queue_q + 4 * i, 4 * sizeof(double));
            }
            s->queue_len--;
        }
        if (p->cam_timeout > 0.0 && e->time - e->camera_time > p->cam_timeout) ev |= AH_SIM_EV_CAM_TIMEOUT;
        if (events) events[j] = ev;

        if (j % rec_every == 0 && (err || nees)) {
            double xt[AH_EST_N], d[AH_EST_N], ne = NAN;
            (void)ah_est_time_update(e, p); /* the estimate at t_{k+1}, as the truth */
            truth_state(s, t1, xt);
            if (ah_est_nees(e, p, t1 + 3, xt, d, &ne) != AH_OK)
                for (i = 0; i < AH_EST_N; ++i) d[i] = NAN;
            if (err) memcpy(err + (size_t)nrec * AH_EST_N, d, sizeof(d));
            if (nees) nees[nrec] = ne;
            nrec++;
        }
    }
    return nrec;
}
