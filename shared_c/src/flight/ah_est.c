/* ah_est.c — the estimator core: parameters, initialisation, the IMU-driven time
 * update (USQUE propagation, thesis eqs 5.25-5.27 with the model of eqs 5.34a-g)
 * and the two measurement-update kernels every measurement model calls. */
#include "ah_est_internal.h"
#include "aerohook/ah_control_defaults.h"

#include <math.h>
#include <string.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

#define N AH_EST_N
#define NSIG AH_EST_NSIG

void ah_est_default_params(const ah_vehicle_t *v, ah_est_params_t *p)
{
    int i;
    memset(p, 0, sizeof(*p));
    p->ut_alpha = 1.0; /* positive weights (W0 = 0 for the mean): no cancellation */
    p->ut_beta = 2.0;  /* optimal for Gaussian priors */
    p->ut_kappa = 0.0;
    p->grp_a = 1.0;
    p->grp_f = 4.0;
    p->gravity = v->gravity;
    p->gyro_noise_density = v->gyro_noise_density;
    p->accel_noise_density = v->accel_noise_density;
    p->gyro_bias_walk = v->gyro_bias_walk;
    p->accel_bias_walk = v->accel_bias_walk;
    p->joint_rate_walk = 20.0; /* servo stops and limit contacts reach ~10 rad/s^2 for ~0.1 s; the encoders
                                  measure theta and theta_dot at 200 Hz, so a loose model costs little (0.5
                                  lost the joints for good when a servo stopped: every encoder frame gated) */
    p->stuck_accel_walk = 2.0;
    p->stuck_samples = 20; /* LSM6DSOX noise is ~30 LSB rms: 20 identical 3-axis samples never happen */
    for (i = 0; i < 3; ++i) p->camera_pos_B[i] = v->camera_pos_B[i];
    for (i = 0; i < 4; ++i) p->camera_q_BC[i] = v->camera_q_BC[i];
    p->cam_pos_sigma = AH_EST_CAM_POS_SIGMA; /* EST_CAM_STD of params.toml */
    p->cam_att_sigma = AH_EST_CAM_ATT_SIGMA;
    p->cam_latency_comp = 1;
    p->cam_max_age = 0.3; /* the delayed-fusion horizon (ah_est_history.h holds 0.336 s) */
    p->cam_relock_frames = 10;
    p->cam_timeout = 1.0;
    p->relock_sigma[0] = 0.1;
    p->relock_sigma[1] = 0.05;
    p->relock_sigma[2] = 0.5;
    /* LSM6DSOX zero-rate level +-1 dps (datasheet table 3): what a change of IMU or an
       unmodelled step can put on the bias at once */
    p->relock_bias_sigma = 0.0175;
    /* half a count: the quantization error (uniform, sd = step / sqrt(12)) stays put
     * while a joint moves slowly, so it does not average out like white noise */
    p->enc_theta_sigma = 0.5 * (v->encoder_counts > 0.0 ? 6.283185307179586 / v->encoder_counts : 1.5e-3);
    p->enc_rate_sigma = 0.007; /* XH430 velocity LSB 0.229 rpm = 0.024 rad/s: 0.024 / sqrt(12) */
    p->baro_sigma = 0.1;
    p->baro_ref_sigma = 0.01;
    p->baro_ref_samples = 100; /* 2 s at 50 Hz: datum to 1 cm */
    p->mag_heading_sigma = 0.05;
    p->mag_ref_W[0] = 0.0; /* ENU: horizontal field towards north (+y), dipping down */
    p->mag_ref_W[1] = 0.2;
    p->mag_ref_W[2] = -0.43;
    p->gating = 1;
    /* chi-square 99.9 % quantiles for 6, 4 and 1 degrees of freedom */
    p->gate_camera = 22.458;
    p->gate_encoders = 18.467;
    p->gate_baro = 10.828;
    p->gate_mag = 10.828;
    p->accel_bias_max = 0.6; /* LSM6DSOX zero-g offset is +-20 mg; generous margin */
    p->gyro_bias_max = 0.1;  /* zero-rate offset +-1 dps */
    p->gyro_max = 35.0;      /* 2000 dps full scale */
    p->accel_max = 160.0;    /* 16 g full scale */
    p->dt_max = 0.1;
    p->pos_max = 1.0e4;
    for (i = 0; i < 2; ++i) {
        p->joint_lo[i] = v->joint_min[i] - 0.3;
        p->joint_hi[i] = v->joint_max[i] + 0.3;
    }
    p->joint_rate_max = 20.0;
    p->alt_max = 1.0e4;
}

static void default_P0(double *P)
{
    static const double sig[N] = {0.05, 0.05, 0.05, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1,
                                  0.01, 0.01, 0.05, 0.05, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01};
    int i;
    for (i = 0; i < N * N; ++i) P[i] = 0.0;
    for (i = 0; i < N; ++i) P[i * N + i] = sig[i] * sig[i];
}

int ah_est_init(ah_est_t *e, const ah_est_params_t *p, const double q0[4], const double *x0, const double *P0)
{
    int st, i;
    double l[N * N];
    if (!e || !p || !q0) return AH_ERR_ARG;
    memset(e, 0, sizeof(*e));
    st = ah_ut_weights(N, p->ut_alpha, p->ut_beta, p->ut_kappa, &e->w);
    if (st != AH_OK) return st;
    if (!(p->grp_f > 0.0) || !(p->grp_a >= 0.0)) return AH_ERR_ARG;
    for (i = 0; i < 4; ++i) e->q[i] = q0[i];
    st = ah_quat_normalize(e->q);
    if (st != AH_OK) return st;
    if (x0) {
        if (!ah_all_finite(x0, N)) return AH_ERR_NONFINITE;
        for (i = 0; i < N; ++i) e->x[i] = x0[i];
    }
    e->x[0] = e->x[1] = e->x[2] = 0.0;
    if (P0) {
        for (i = 0; i < N * N; ++i) e->P[i] = P0[i];
        ah_symmetrize(e->P, N);
        for (i = 0; i < N * N; ++i) l[i] = e->P[i];
        if (ah_chol(l, N) != AH_OK) return AH_ERR_NOT_PD;
    } else {
        default_P0(e->P);
    }
    return AH_OK;
}

int ah_est_reject_input(ah_est_t *e, int sensor, int status)
{
    e->stats[sensor].invalid++;
    e->faults |= sensor == AH_EST_IMU ? AH_EST_FAULT_IMU_INPUT : AH_EST_FAULT_MEAS_INPUT;
    return status;
}

static void clamp_biases(ah_est_t *e, const ah_est_params_t *p)
{
    int i;
    for (i = 0; i < 3; ++i) {
        double *ba = &e->x[AH_EST_BA + i], *bg = &e->x[AH_EST_BG + i];
        if (*ba > p->accel_bias_max) *ba = p->accel_bias_max;
        if (*ba < -p->accel_bias_max) *ba = -p->accel_bias_max;
        if (*bg > p->gyro_bias_max) *bg = p->gyro_bias_max;
        if (*bg < -p->gyro_bias_max) *bg = -p->gyro_bias_max;
    }
}

/* A covariance that failed its Cholesky factorization: symmetrize, then add a
 * growing diagonal load; as a last resort keep only the (floored) diagonal. */
static void repair_cov(ah_est_t *e)
{
    int i, k;
    double tr = 0.0;
    ah_symmetrize(e->P, N);
    for (i = 0; i < N; ++i) tr += fabs(e->P[i * N + i]);
    if (!ah_all_finite(e->P, N * N) || !(tr > 0.0)) {
        default_P0(e->P);
        return;
    }
    for (k = 0; k < 4; ++k) {
        double eps = tr / N * 1e-9 * pow(100.0, k);
        for (i = 0; i < N; ++i) e->P[i * N + i] += eps;
        for (i = 0; i < N * N; ++i) e->L[i] = e->P[i];
        if (ah_chol(e->L, N) == AH_OK) return;
    }
    for (i = 0; i < N * N; ++i)
        if (i % (N + 1) != 0) e->P[i] = 0.0;
    for (i = 0; i < N; ++i) {
        double d = fabs(e->P[i * N + i]);
        e->P[i * N + i] = d > 1e-12 ? d : 1e-12;
    }
}

/* The square root of P (eq 5.8) is the Cholesky factor of P with the states in the
 * order [attitude, b_a, b_g, v, p, theta, theta_dot]: the three inputs on which the
 * time update depends nonlinearly come first, so (L being lower triangular) the
 * sigma points of columns 9..18 leave them at their means. The predict below uses
 * that to evaluate the nonlinear part at 19 instead of 39 points, exactly. */
static const int perm[N] = {0, 1, 2, 13, 14, 15, 16, 17, 18, 6, 7, 8, 3, 4, 5, 9, 10, 11, 12};
#define NNL 9 /* leading nonlinear inputs in that order */

/* e->L (lower triangle) = Cholesky factor of P in the order perm. Works in the
 * scratch e->L only, so a failure leaves P as it was. */
static int factor(ah_est_t *e)
{
    double inv[N];
    int first[N]; /* first structurally non-zero column of each row: the factor keeps
                     this profile (skyline), so the joint states, uncoupled from the
                     rest, cost almost nothing; the numbers are the same bit for bit */
    int i, j, k;
    for (i = 0; i < N; ++i) {
        const double *prow = e->P + perm[i] * N;
        double *li = e->L + i * N;
        first[i] = i;
        for (j = 0; j <= i; ++j) {
            li[j] = prow[perm[j]];
            if (li[j] != 0.0 && j < first[i]) first[i] = j;
        }
    }
    for (i = 0; i < N; ++i) {
        double *li = e->L + i * N;
        for (j = 0; j < first[i]; ++j) li[j] = 0.0;
        for (j = first[i]; j <= i; ++j) {
            const double *lj = e->L + j * N;
            double s = li[j];
            for (k = first[i] > first[j] ? first[i] : first[j]; k < j; ++k) s -= li[k] * lj[k];
            if (j < i) {
                li[j] = s * inv[j];
            } else {
                if (!(s > 0.0) || !isfinite(s)) return AH_ERR_NOT_PD; /* also catches NaN */
                li[i] = sqrt(s);
                inv[i] = 1.0 / li[i];
            }
        }
    }
    return AH_OK;
}

static int factor_or_repair(ah_est_t *e)
{
    int st = factor(e);
    if (st == AH_OK) return AH_OK;
    repair_cov(e);
    e->cov_repairs++;
    e->faults |= AH_EST_FAULT_COV_REPAIRED;
    return factor(e);
}

int ah_est_sigma(ah_est_t *e, const ah_est_params_t *p)
{
    int i, j, st;
    st = factor_or_repair(e);
    if (st != AH_OK) return st;
    for (j = 0; j < N; ++j) e->chi[j] = e->x[j]; /* eq 5.8a */
    for (j = 0; j < N; ++j) {
        double *plus = e->chi + (1 + j) * N, *minus = e->chi + (1 + N + j) * N;
        for (i = 0; i < N; ++i) {
            double d = i >= j ? e->w.gamma * e->L[i * N + j] : 0.0; /* eqs 5.8b-c */
            plus[perm[i]] = e->x[perm[i]] + d;
            minus[perm[i]] = e->x[perm[i]] - d;
        }
    }
    /* eqs 5.22, 5.25; columns 3.. leave the attitude error at zero: q_i = q_hat */
    for (i = 0; i < NSIG; ++i) {
        int col = i == 0 ? -1 : (i - 1) % N;
        if (col >= 0 && col < 3) {
            double dq[4];
            ah_quat_from_grp(e->chi + i * N + AH_EST_ATT, p->grp_a, p->grp_f, dq);
            ah_quat_mul(e->q, dq, e->qsig + 4 * i);
        } else {
            for (j = 0; j < 4; ++j) e->qsig[4 * i + j] = e->q[j];
        }
    }
    return AH_OK;
}

/* GRP of the rotation from a to b, a^-1 (x) b (eqs 5.27 + 5.21), taking the
 * quaternion sign with w >= 0 (q and -q are the same rotation). */
static void grp_between(const double a[4], const double b[4], const ah_est_params_t *p, double out[3])
{
    double ac[4], dq[4];
    ah_quat_conj(a, ac);
    ah_quat_mul(ac, b, dq);
    if (dq[0] < 0.0) {
        dq[0] = -dq[0]; dq[1] = -dq[1]; dq[2] = -dq[2]; dq[3] = -dq[3];
    }
    ah_grp_from_quat(dq, p->grp_a, p->grp_f, out);
}

/* Commit a new mean (xnew; the caller has updated P, after checking every input
 * of that update finite): fold the attitude error into qbase (eq 5.30) and reset
 * it, clamp biases. */
static int commit(ah_est_t *e, const ah_est_params_t *p, const double qbase[4], const double *xnew, int sensor)
{
    double dq[4], qn[4];
    int i;
    if (!ah_all_finite(xnew, N)) {
        e->faults |= AH_EST_FAULT_NUMERIC;
        return AH_ERR_NONFINITE;
    }
    ah_quat_from_grp(xnew + AH_EST_ATT, p->grp_a, p->grp_f, dq);
    ah_quat_mul(qbase, dq, qn);
    if (ah_quat_normalize(qn) != AH_OK) {
        e->faults |= AH_EST_FAULT_NUMERIC;
        return AH_ERR_NONFINITE;
    }
    for (i = 0; i < 4; ++i) e->q[i] = qn[i];
    for (i = 0; i < N; ++i) e->x[i] = xnew[i];
    e->x[0] = e->x[1] = e->x[2] = 0.0;
    clamp_biases(e, p);
    e->stats[sensor].accepted++;
    return AH_OK;
}

static int bad_vec(const double *v, int n, double lim)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(v[i])) return AH_ERR_NONFINITE;
        if (fabs(v[i]) > lim) return AH_ERR_RANGE;
    }
    return AH_OK;
}

int ah_est_predict(ah_est_t *e, const ah_est_params_t *p, const double gyro_B[3], const double accel_B[3], double dt)
{
    /* The propagated sigma point is Y_i = A chi_i + E n_i: A the linear part of eqs
     * 5.34a,c,e-g (p += v dt, theta += theta_dot dt, the attitude rows zero), n_i =
     * [dtheta_i (eqs 5.25-5.27, 5.21), R(q_i) a_hat_i dt + g_W dt (eq 5.34d)] the
     * nonlinear part, which depends on attitude, b_a and b_g only. The UT moments
     * (eq 5.12) of Y follow exactly from those of chi (mean x, covariance P) and of
     * n: cov Y = A P A^T + A C E^T + E C^T A^T + E D E^T with C = sum W (chi_i - x)
     * (n_i - n_bar)^T and D = sum W (n_i - n_bar)(n_i - n_bar)^T. Columns 9..18 of
     * the square root leave n_i = n_0, so n is evaluated at 19 points. */
    static const int nrow[6] = {AH_EST_ATT, AH_EST_ATT + 1, AH_EST_ATT + 2, AH_EST_VEL, AH_EST_VEL + 1, AH_EST_VEL + 2};
    double nl[(2 * NNL + 1) * 6], nbar[6], C[N * 6], D[36], xmean[N], q0[4], qtmp[4 * (2 * NNL + 1)];
    double *P, W, accel_ok[3];
    int i, j, k, st, use_accel, npt, accel_bad;
    if (!e || !p || !gyro_B || !accel_B) return AH_ERR_ARG;
    P = e->P;
    W = e->w.wi;
    st = bad_vec(gyro_B, 3, p->gyro_max);
    if (st == AH_OK && !isfinite(dt)) st = AH_ERR_NONFINITE;
    if (st == AH_OK && !(dt > 0.0 && dt <= p->dt_max)) st = AH_ERR_RANGE;
    if (st != AH_OK) return ah_est_reject_input(e, AH_EST_IMU, st);
    accel_bad = bad_vec(accel_B, 3, p->accel_max) != AH_OK;

    /* a frozen accelerometer repeats its output bit for bit; real samples carry noise */
    if (accel_bad) {
        /* gyro-only propagation: the attitude on the gyro (eq 5.26), the velocity without
         * its specific force (held, with the stuck-accelerometer walk) */
        e->stats[AH_EST_IMU].invalid++;
        e->faults |= AH_EST_FAULT_IMU_INPUT | AH_EST_FAULT_ACCEL_STUCK;
        for (i = 0; i < 3; ++i) accel_ok[i] = e->accel_last[i];
        accel_B = accel_ok;
    } else if (accel_B[0] == e->accel_last[0] && accel_B[1] == e->accel_last[1] && accel_B[2] == e->accel_last[2]) {
        if (e->accel_same < p->stuck_samples) e->accel_same++;
    } else {
        e->accel_same = 0;
    }
    for (i = 0; i < 3; ++i) e->accel_last[i] = accel_B[i];
    e->accel_stuck = p->stuck_samples > 0 && e->accel_same >= p->stuck_samples;
    if (e->accel_stuck) e->faults |= AH_EST_FAULT_ACCEL_STUCK;
    use_accel = !e->accel_stuck && !accel_bad;

    st = factor_or_repair(e);
    if (st != AH_OK) return st;
    /* nonlinear part at the centre (point 0) and at the 2 x 9 points of the leading
     * columns; only their attitude, b_a and b_g (permuted rows 0..8) matter */
    for (npt = 0; npt < 2 * NNL + 1; ++npt) {
        int col = (npt - 1) / 2;
        double sgn = npt == 0 ? 0.0 : ((npt - 1) % 2 == 0 ? e->w.gamma : -e->w.gamma);
        double att[3], w_hat[3], a_hat[3], a_W[3], qi[4], *n = nl + 6 * npt;
        for (k = 0; k < 3; ++k) {
            double datt = 0.0, dba = 0.0, dbg = 0.0;
            if (npt > 0) {
                if (k >= col) datt = sgn * e->L[k * N + col];
                if (3 + k >= col) dba = sgn * e->L[(3 + k) * N + col];
                if (6 + k >= col) dbg = sgn * e->L[(6 + k) * N + col];
            }
            att[k] = e->x[AH_EST_ATT + k] + datt;
            a_hat[k] = accel_B[k] - (e->x[AH_EST_BA + k] + dba); /* eq 5.32 */
            w_hat[k] = gyro_B[k] - (e->x[AH_EST_BG + k] + dbg);
        }
        if (npt == 0 || col >= 3) {
            for (k = 0; k < 4; ++k) qi[k] = e->q[k];
        } else {
            double dq[4];
            ah_quat_from_grp(att, p->grp_a, p->grp_f, dq); /* eq 5.22 */
            ah_quat_mul(e->q, dq, qi);                     /* eq 5.25 */
        }
        if (npt > 0 && col >= 6) {
            /* a b_g column: the attitude and b_a rows lie above it in L, so attitude
             * and a_hat are those of the centre, and so is a_W */
            for (k = 0; k < 3; ++k) n[3 + k] = nl[3 + k];
        } else {
            /* eq 5.34d with the specific force of docs/conventions.md: a_W = R(q) a_hat + g_W, g_W = -g z */
            ah_quat_rotate(qi, a_hat, a_W);
            a_W[2] -= p->gravity;
            for (k = 0; k < 3; ++k) n[3 + k] = use_accel ? a_W[k] * dt : 0.0;
        }
        ah_quat_propagate(qi, w_hat, dt, qtmp + 4 * npt); /* eqs 5.26 / 5.34b */
    }
    for (i = 0; i < 4; ++i) q0[i] = qtmp[i];
    nl[0] = nl[1] = nl[2] = 0.0; /* the centre is the reference, eq 5.27 */
    for (npt = 1; npt < 2 * NNL + 1; ++npt) grp_between(q0, qtmp + 4 * npt, p, nl + 6 * npt); /* eqs 5.27, 5.21 */

    /* mean of n (eq 5.12a): the 2 (N - 9) points of the trailing columns repeat n_0 */
    for (k = 0; k < 6; ++k) {
        double acc = (e->w.wm0 + 2.0 * (N - NNL) * W) * nl[k];
        for (npt = 1; npt < 2 * NNL + 1; ++npt) acc += W * nl[6 * npt + k];
        nbar[k] = acc;
    }
    /* D = sum W_c (n_i - n_bar)(n_i - n_bar)^T */
    for (k = 0; k < 36; ++k) D[k] = 0.0;
    for (npt = 0; npt < 2 * NNL + 1; ++npt) {
        double d[6], wk = npt == 0 ? e->w.wc0 + 2.0 * (N - NNL) * W : W;
        for (k = 0; k < 6; ++k) d[k] = nl[6 * npt + k] - nbar[k];
        for (k = 0; k < 6; ++k)
            for (j = 0; j <= k; ++j) D[6 * k + j] += wk * d[k] * d[j];
    }
    for (k = 0; k < 6; ++k)
        for (j = 0; j < k; ++j) D[6 * j + k] = D[6 * k + j];
    /* C = sum W (chi_i - x)(n_i - n_bar)^T = W gamma sum_j l_j (n_j+ - n_j-)^T, j < 9 */
    for (k = 0; k < N * 6; ++k) C[k] = 0.0;
    for (j = 0; j < NNL; ++j) {
        const double *np_ = nl + 6 * (1 + 2 * j), *nm = nl + 6 * (2 + 2 * j);
        for (i = j; i < N; ++i) {
            double l = W * e->w.gamma * e->L[i * N + j];
            double *crow = C + 6 * perm[i];
            for (k = 0; k < 6; ++k) crow[k] += l * (np_[k] - nm[k]);
        }
    }
    /* A applied to C's rows (AC), in place: attitude rows vanish, p += v dt, theta += theta_dot dt */
    for (k = 0; k < 6; ++k) {
        for (i = 0; i < 3; ++i) {
            C[6 * (AH_EST_ATT + i) + k] = 0.0;
            C[6 * (AH_EST_POS + i) + k] += dt * C[6 * (AH_EST_VEL + i) + k];
        }
        for (i = 0; i < 2; ++i) C[6 * (AH_EST_TH + i) + k] += dt * C[6 * (AH_EST_THD + i) + k];
    }
    /* mean: A x + E n_bar */
    for (i = 0; i < N; ++i) xmean[i] = e->x[i];
    for (i = 0; i < 3; ++i) {
        xmean[AH_EST_POS + i] += dt * e->x[AH_EST_VEL + i];
        xmean[AH_EST_ATT + i] = nbar[i];
        xmean[AH_EST_VEL + i] += nbar[3 + i];
    }
    for (i = 0; i < 2; ++i) xmean[AH_EST_TH + i] += dt * e->x[AH_EST_THD + i];
    /* every input of the covariance below is now known: check before P is touched */
    if (!ah_all_finite(nl, 6 * (2 * NNL + 1)) || !ah_all_finite(xmean, N) || !ah_all_finite(q0, 4)) {
        e->faults |= AH_EST_FAULT_NUMERIC;
        return AH_ERR_NONFINITE;
    }

    /* A P A^T in place, rows then columns (the v and theta_dot rows / columns that
     * feed p and theta are not changed by A) */
    for (j = 0; j < N; ++j) {
        for (i = 0; i < 3; ++i) {
            P[(AH_EST_ATT + i) * N + j] = 0.0;
            P[(AH_EST_POS + i) * N + j] += dt * P[(AH_EST_VEL + i) * N + j];
        }
        for (i = 0; i < 2; ++i) P[(AH_EST_TH + i) * N + j] += dt * P[(AH_EST_THD + i) * N + j];
    }
    for (i = 0; i < N; ++i) {
        double *row = P + i * N;
        for (k = 0; k < 3; ++k) {
            row[AH_EST_ATT + k] = 0.0;
            row[AH_EST_POS + k] += dt * row[AH_EST_VEL + k];
        }
        for (k = 0; k < 2; ++k) row[AH_EST_TH + k] += dt * row[AH_EST_THD + k];
    }
    /* + A C E^T + E C^T A^T + E D E^T */
    for (i = 0; i < N; ++i)
        for (k = 0; k < 6; ++k) {
            P[i * N + nrow[k]] += C[6 * i + k];
            P[nrow[k] * N + i] += C[6 * i + k];
        }
    for (k = 0; k < 6; ++k)
        for (j = 0; j < 6; ++j) P[nrow[k] * N + nrow[j]] += D[6 * k + j];

    /* eq 5.14 with the discretized densities of eqs 3.87-3.90 */
    for (k = 0; k < 3; ++k) {
        double qa = p->accel_noise_density * p->accel_noise_density * dt;
        if (!use_accel) qa += p->stuck_accel_walk * p->stuck_accel_walk * dt;
        P[(AH_EST_ATT + k) * (N + 1)] += p->gyro_noise_density * p->gyro_noise_density * dt;
        P[(AH_EST_VEL + k) * (N + 1)] += qa;
        P[(AH_EST_BA + k) * (N + 1)] += p->accel_bias_walk * p->accel_bias_walk * dt;
        P[(AH_EST_BG + k) * (N + 1)] += p->gyro_bias_walk * p->gyro_bias_walk * dt;
    }
    for (k = 0; k < 2; ++k) P[(AH_EST_THD + k) * (N + 1)] += p->joint_rate_walk * p->joint_rate_walk * dt;
    ah_symmetrize(P, N); /* rounding-level asymmetry of A P A^T */

    /* the centre point carries the quaternion; the mean error is folded in (eq 5.30) */
    st = commit(e, p, q0, xmean, AH_EST_IMU);
    if (st != AH_OK) return st;
    for (k = 0; k < 3; ++k) e->omega_hat[k] = gyro_B[k] - e->x[AH_EST_BG + k];
    e->time += dt;
    if (p->cam_timeout > 0.0 && e->time - e->camera_time > p->cam_timeout) e->faults |= AH_EST_FAULT_CAM_TIMEOUT;
    return AH_OK;
}

/* z - zmean, S = Pzz + R = Ls Ls^T, gate on |Ls^-1 y|^2, then with U = Pxz Ls^-T:
 * K y = U Ls^-1 y and K Pxz^T = U U^T, so x+ = x + U u and P+ = P - U U^T
 * (eqs 5.17-5.19, one triangular solve per row instead of two). pxz is N x m,
 * s holds Pzz on entry. */
static int kalman_step(ah_est_t *e, const ah_est_params_t *p, int m, const double *zmean, double *s,
                       const double *pxz, const double *z, const double *r, double gate, int sensor)
{
    double y[AH_EST_MEAS_MAX], u[AH_EST_MEAS_MAX], U[N * AH_EST_MEAS_MAX], xnew[N], nis = 0.0;
    int act[N], nact = 0, i, a, b, c;
    for (i = 0; i < m; ++i) {
        s[i * m + i] += r[i];
        y[i] = z[i] - zmean[i];
    }
    ah_symmetrize(s, m);
    if (ah_chol(s, m) != AH_OK) {
        e->faults |= AH_EST_FAULT_NUMERIC;
        return AH_ERR_NOT_PD;
    }
    ah_trsv_lower(s, m, y, u);
    for (i = 0; i < m; ++i) nis += u[i] * u[i];
    if (!isfinite(nis)) {
        e->faults |= AH_EST_FAULT_NUMERIC;
        return AH_ERR_NONFINITE;
    }
    e->stats[sensor].last_nis = nis;
    if (p->gating && nis > gate) {
        e->stats[sensor].gated++;
        e->faults |= AH_EST_FAULT_GATED;
        return AH_EST_GATED;
    }
    /* rows of Pxz that are exactly zero give zero rows of U: those states (e.g. the
     * joints, uncoupled from the body) are left alone, exactly */
    for (i = 0; i < N; ++i) {
        const double *row = pxz + i * m;
        int nz = 0;
        for (c = 0; c < m; ++c) nz |= row[c] != 0.0;
        if (nz) {
            ah_trsv_lower(s, m, row, U + nact * m); /* Ls U_i = Pxz_i */
            act[nact++] = i;
        }
    }
    if (!ah_all_finite(U, nact * m)) {
        e->faults |= AH_EST_FAULT_NUMERIC;
        return AH_ERR_NONFINITE;
    }
    for (i = 0; i < N; ++i) xnew[i] = e->x[i];
    for (a = 0; a < nact; ++a) {
        const double *ua = U + a * m;
        double acc = xnew[act[a]];
        for (c = 0; c < m; ++c) acc += ua[c] * u[c];
        xnew[act[a]] = acc;
    }
    if (!ah_all_finite(xnew, N)) {
        e->faults |= AH_EST_FAULT_NUMERIC;
        return AH_ERR_NONFINITE;
    }
    /* inputs and U are finite: P - U U^T can be written in place */
    for (a = 0; a < nact; ++a) {
        const double *ua = U + a * m;
        for (b = 0; b <= a; ++b) {
            const double *ub = U + b * m;
            double acc = 0.0;
            for (c = 0; c < m; ++c) acc += ua[c] * ub[c];
            e->P[act[a] * N + act[b]] -= acc;
            if (b != a) e->P[act[b] * N + act[a]] -= acc;
        }
    }
    return commit(e, p, e->q, xnew, sensor);
}

int ah_est_ut_update(ah_est_t *e, const ah_est_params_t *p, int m, const double *zsig, const double *z,
                     const double *r, double gate, int sensor)
{
    double zmean[AH_EST_MEAS_MAX], s[AH_EST_MEAS_MAX * AH_EST_MEAS_MAX], pxz[N * AH_EST_MEAS_MAX];
    if (m < 1 || m > AH_EST_MEAS_MAX) return AH_ERR_ARG;
    ah_ut_mean_cov(&e->w, m, zsig, zmean, s);                     /* eq 5.19c, 5.15 */
    ah_ut_cross_cov(&e->w, N, e->chi, e->x, m, zsig, zmean, pxz); /* eq 5.19d */
    return kalman_step(e, p, m, zmean, s, pxz, z, r, gate, sensor);
}

int ah_est_linear_update(ah_est_t *e, const ah_est_params_t *p, int m, const int *idx, const double *z,
                         const double *r, double gate, int sensor)
{
    double zmean[AH_EST_MEAS_MAX], s[AH_EST_MEAS_MAX * AH_EST_MEAS_MAX], pxz[N * AH_EST_MEAS_MAX];
    int i, j;
    if (m < 1 || m > AH_EST_MEAS_MAX) return AH_ERR_ARG;
    for (i = 0; i < m; ++i) {
        zmean[i] = e->x[idx[i]];
        for (j = 0; j < m; ++j) s[i * m + j] = e->P[idx[i] * N + idx[j]];
    }
    for (i = 0; i < N; ++i)
        for (j = 0; j < m; ++j) pxz[i * m + j] = e->P[i * N + idx[j]];
    return kalman_step(e, p, m, zmean, s, pxz, z, r, gate, sensor);
}

int ah_est_nees(const ah_est_t *e, const ah_est_params_t *p, const double q_true[4], const double *x_true,
                double *err, double *nees)
{
    double l[N * N], u[N], d[N];
    int i;
    if (!e || !p || !q_true || !x_true || !nees) return AH_ERR_ARG;
    grp_between(e->q, q_true, p, d + AH_EST_ATT);
    for (i = 3; i < N; ++i) d[i] = x_true[i] - e->x[i];
    for (i = 0; i < N * N; ++i) l[i] = e->P[i];
    if (ah_chol(l, N) != AH_OK) return AH_ERR_NOT_PD;
    ah_trsv_lower(l, N, d, u);
    *nees = 0.0;
    for (i = 0; i < N; ++i) *nees += u[i] * u[i];
    if (err)
        for (i = 0; i < N; ++i) err[i] = d[i];
    return AH_OK;
}
