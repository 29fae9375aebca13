/* ah_est_history.h — delayed camera fusion for the estimator of ah_est.h: a fixed
 * ring of the IMU-rate motion the filter propagated (what PX4's EKF2 keeps in its IMU
 * and output-predictor buffers), so that a camera frame exposed `age` seconds ago is
 * fused at its exposure time and the correction carried forward to now.
 *
 * Each ring entry holds what one or more accepted time updates (eqs 5.25-5.27, 5.34)
 * added to the state, independent of any correction fused since: the time step, the
 * velocity increment dv = R(q) (a_m - b_a) dt + g_W dt (eq 5.34d), its double
 * integral and the body-frame attitude increment dq (eq 5.26). With them the state at
 * the exposure time s is, exactly for the linear rows of eq 5.34 (p += v dt):
 *   p_s = p - v T + D,  q_s = q (x) Dq^-1,   T = now - s,
 *   D = sum_j dt_j sum_{i >= j} dv_i,   Dq = dq_s (x) ... (x) dq_now,
 * and the camera's prediction for each sigma point of the CURRENT state is formed
 * through that map (eqs 5.28-5.29 and 5.37 at time s, including what a gyro or
 * accelerometer bias error, an attitude error and the velocity do over T). The
 * unscented update (eqs 5.15-5.19) then correlates the frame with the current state
 * through the backward map: the same correction as fusing the frame at s and
 * propagating it forward, up to the process noise added over T (far below the
 * camera's noise at T <= 0.3 s), at the cost of one camera update and no
 * re-propagation. Entries are in float: 48 bytes each.
 *
 * A frame older than the history (or than p->cam_max_age) is rejected and counted
 * (AH_EST_LATE), never fused as if fresh. */
#ifndef AH_EST_HISTORY_H
#define AH_EST_HISTORY_H

#include "aerohook/ah_est.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_EST_HIST_LEN 168 /* entries: 0.336 s at the default 2 ms per entry */
#define AH_EST_LATE 3       /* return code (> 0): the frame is older than the history: rejected */

typedef struct {
    float dt;      /* [s] */
    float dv[3];   /* velocity increment, gravity included [m/s] */
    float dint[3]; /* sum_j dt_j sum_{i >= j, i in entry} dv_i [m] */
    float tint;    /* sum_j dt_j sum_{i >= j, i in entry} dt_i [s^2] */
    float dq[4];   /* body-frame attitude increment over the entry */
} ah_est_hist_entry_t;

typedef struct {
    ah_est_hist_entry_t ring[AH_EST_HIST_LEN];
    int newest;       /* index of the newest closed entry */
    int count;        /* closed entries */
    double entry_dt;  /* an entry closes once it spans this long [s] */
    /* the entry being accumulated, in double */
    double o_dt, o_dv[3], o_dint[3], o_tint, o_dq[4];
    uint32_t fused;   /* frames fused at their exposure time */
    uint32_t late;    /* frames older than the history or than cam_max_age: rejected */
    uint32_t early;   /* frames stamped after the newest IMU sample (beyond a step): rejected */
} ah_est_hist_t;

/* Empty history; entry_dt [s] (<= 0: 2 ms). Call with every ah_est_init. */
void ah_est_hist_init(ah_est_hist_t *h, double entry_dt);
/* ah_est_time_update that also records the step in h (only when it was accepted). */
int ah_est_time_update_hist(ah_est_t *e, const ah_est_params_t *p, ah_est_hist_t *h);
/* ah_est_predict that also records the step in h (only when it was accepted). */
int ah_est_predict_hist(ah_est_t *e, const ah_est_params_t *p, ah_est_hist_t *h, const double gyro_B[3],
                        const double accel_B[3], double dt);
/* Time the history covers [s]. */
double ah_est_hist_span(const ah_est_hist_t *h);
/* The backward map over the last T seconds: D (3) and Dq (4) as defined above, and
 * Tint = sum_j dt_j sum_{i >= j} dt_i (the accelerometer-bias lever of D). AH_EST_LATE
 * when the history is shorter than T. */
int ah_est_hist_back(const ah_est_hist_t *h, double T, double D[3], double Dq[4], double *Tint);
/* Camera pose (as ah_est_update_camera) exposed age seconds before the filter's last
 * predict, fused at its exposure time. AH_EST_LATE (counted in h->late and as an
 * invalid camera sample) when age > p->cam_max_age or older than the history;
 * age < -(one IMU step) is rejected as AH_ERR_RANGE (counted in h->early). */
int ah_est_update_camera_at(ah_est_t *e, const ah_est_params_t *p, ah_est_hist_t *h, const double p_WC[3],
                            const double q_WC[4], double age);
/* Body pose variant (the fixed camera transform applied, as ah_est_update_body_pose). */
int ah_est_update_body_pose_at(ah_est_t *e, const ah_est_params_t *p, ah_est_hist_t *h, const double p_W[3],
                               const double q_WB[4], double age);

#ifdef __cplusplus
}
#endif
#endif /* AH_EST_HISTORY_H */
