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
    p->predict_div = 2;    /* the time update at 500 Hz from the 1 kHz IMU, in phase with control */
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
 * order [attitude, b_g, b_a, v, p, theta, theta_dot]: the three inputs on which the
 * time update depends nonlinearly come first, so (L being lower triangular) the
 * sigma points of columns 9..18 leave them at their means, and those of the b_a
 * columns 6..8 leave the attitude and b_g at theirs. The predict uses that to
 * evaluate the nonlinear part at 19 instead of 39 points, exactly; a measurement of
 * the attitude alone (the magnetometer) needs the 7 points of columns 0..2. */
const int ah_est_perm[AH_EST_N] = {0, 1, 2, 16, 17, 18, 13, 14, 15, 6, 7, 8, 3, 4, 5, 9, 10, 11, 12};
#define perm ah_est_perm

/* Columns 0..ncols-1 of e->L (lower triangle) = Cholesky factor of P in the order
 * perm; the leading columns need only the leading block and the rows below it, and
 * are the same numbers bit for bit as those of the whole factor. Works in the
 * scratch e->L only, so a failure leaves P as it was. */
static int factor(ah_est_t *e, int ncols)
{
    double inv[N];
    int first[N]; /* first structurally non-zero column of each row: the factor keeps
                     this profile (skyline), so the joint states, uncoupled from the
                     rest, cost almost nothing; the numbers are the same bit for bit */
    int i, j, k;
    for (i = 0; i < N; ++i) {
        const double *prow = e->P + perm[i] * N;
        double *li = e->L + i * N;
        const int top = i < ncols ? i : ncols - 1;
        int f = 0;
        while (f <= top && prow[perm[f]] == 0.0) li[f++] = 0.0;
        if (f > i) return AH_ERR_NOT_PD; /* a zero diagonal */
        first[i] = f;
        for (j = f; j <= top; ++j) {
            const double *lj = e->L + j * N;
            double s = prow[perm[j]];
            for (k = f > first[j] ? f : first[j]; k < j; ++k) s -= li[k] * lj[k];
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

int ah_est_factor(ah_est_t *e, int ncols)
{
    int st = factor(e, ncols);
    if (st == AH_OK) return AH_OK;
    repair_cov(e);
    e->cov_repairs++;
    e->faults |= AH_EST_FAULT_COV_REPAIRED;
    return factor(e, ncols);
}

int ah_est_sigma_cols(ah_est_t *e, const ah_est_params_t *p, int ncols)
{
    int i, j, st;
    if (ncols < 1 || ncols > N) return AH_ERR_ARG;
    st = ah_est_factor(e, N); /* all of P checked positive definite, whatever ncols */
    if (st != AH_OK) return st;
    for (j = 0; j < N; ++j) e->chi[j] = e->x[j]; /* eq 5.8a */
    for (j = 0; j < ncols; ++j) {
        double *plus = e->chi + (1 + j) * N, *minus = e->chi + (1 + ncols + j) * N;
        for (i = 0; i < N; ++i) {
            double d = i >= j ? e->w.gamma * e->L[i * N + j] : 0.0; /* eqs 5.8b-c */
            plus[perm[i]] = e->x[perm[i]] + d;
            minus[perm[i]] = e->x[perm[i]] - d;
        }
    }
    /* eqs 5.22, 5.25; columns 3.. leave the attitude error at zero: q_i = q_hat */
    for (i = 0; i < 1 + 2 * ncols; ++i) {
        int col = i == 0 ? -1 : (i - 1) % ncols;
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
void ah_est_grp_between(const double a[4], const double b[4], const ah_est_params_t *p, double out[3])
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
int ah_est_commit(ah_est_t *e, const ah_est_params_t *p, const double qbase[4], const double *xnew, int sensor)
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

/* Ls x = b for the m x m lower-triangular Ls of kalman_step (its diagonal is positive:
 * it comes from a successful ah_chol): ah_trsv_lower's arithmetic without its checks,
 * called once per active row */
static void solve_lower(const double *l, int m, const double *b, double *x)
{
    int i, k;
    for (i = 0; i < m; ++i) {
        double s = b[i];
        for (k = 0; k < i; ++k) s -= l[i * m + k] * x[k];
        x[i] = s / l[i * m + i];
    }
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
            solve_lower(s, m, row, U + nact * m); /* Ls U_i = Pxz_i */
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
    return ah_est_commit(e, p, e->q, xnew, sensor);
}

int ah_est_sigma_lead(ah_est_t *e, const ah_est_params_t *p, int ncols)
{
    int i, j, st;
    if (ncols < 1 || ncols > 3) return AH_ERR_ARG;
    st = ah_est_factor(e, ncols);
    if (st != AH_OK) return st;
    for (i = 0; i < 1 + 2 * ncols; ++i) {
        double *c = e->chi + i * N, dq[4];
        int col = i == 0 ? -1 : (i - 1) % ncols;
        double g = i == 0 ? 0.0 : (i <= ncols ? e->w.gamma : -e->w.gamma);
        for (j = 0; j < N; ++j) c[j] = e->x[j];
        if (col >= 0)
            for (j = col; j < 3; ++j) c[perm[j]] += g * e->L[j * N + col]; /* eqs 5.8b-c, attitude rows */
        ah_quat_from_grp(c + AH_EST_ATT, p->grp_a, p->grp_f, dq);             /* eq 5.22 */
        ah_quat_mul(e->q, dq, e->qsig + 4 * i);                                /* eq 5.25 */
    }
    return AH_OK;
}

int ah_est_ut_update_lead(ah_est_t *e, const ah_est_params_t *p, int ncols, int m, const double *zsig,
                          const double *z, const double *r, double gate, int sensor)
{
    /* the 2 (N - ncols) points of the trailing columns repeat z_0: they add to the
     * centre's weights, and their +/- pairs cancel in Pxz (eqs 5.12, 5.19d) */
    double zmean[AH_EST_MEAS_MAX], s[AH_EST_MEAS_MAX * AH_EST_MEAS_MAX], pxz[N * AH_EST_MEAS_MAX];
    double d[AH_EST_MEAS_MAX], W = e->w.wi, wm0 = e->w.wm0 + 2.0 * (N - ncols) * W;
    double wc0 = e->w.wc0 + 2.0 * (N - ncols) * W;
    int i, j, k, c;
    if (m < 1 || m > AH_EST_MEAS_MAX || ncols < 1 || ncols > N) return AH_ERR_ARG;
    for (c = 0; c < m; ++c) {
        double acc = wm0 * zsig[c];
        for (k = 1; k < 1 + 2 * ncols; ++k) acc += W * zsig[k * m + c];
        zmean[c] = acc;
    }
    for (i = 0; i < m * m; ++i) s[i] = 0.0;
    for (k = 0; k < 1 + 2 * ncols; ++k) {
        double wk = k == 0 ? wc0 : W;
        for (c = 0; c < m; ++c) d[c] = zsig[k * m + c] - zmean[c];
        for (i = 0; i < m; ++i)
            for (j = 0; j <= i; ++j) s[i * m + j] += wk * d[i] * d[j];
    }
    for (i = 0; i < m; ++i)
        for (j = 0; j < i; ++j) s[j * m + i] = s[i * m + j];
    /* Pxz = W gamma sum_j l_j (z_j+ - z_j-)^T over the leading columns */
    for (i = 0; i < N * m; ++i) pxz[i] = 0.0;
    for (j = 0; j < ncols; ++j) {
        const double *zp = zsig + (1 + j) * m, *zm = zsig + (1 + ncols + j) * m;
        for (i = j; i < N; ++i) {
            double l = W * e->w.gamma * e->L[i * N + j];
            double *row = pxz + perm[i] * m;
            for (c = 0; c < m; ++c) row[c] += l * (zp[c] - zm[c]);
        }
    }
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
    ah_est_grp_between(e->q, q_true, p, d + AH_EST_ATT);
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
