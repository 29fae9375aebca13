/* ah_est_predict.c — the IMU-driven time update of the estimator (USQUE propagation,
 * thesis eqs 5.25-5.27 with the model of eqs 5.34a-g) and the accumulator that lets it
 * run at a fraction of the IMU rate.
 *
 * Each IMU sample n (rate w_n and specific force a_n, held over its step dt_n as the
 * thesis's discrete model takes them) is folded into sums from which the delta
 * angle and delta velocity over the whole interval follow for ANY pair of biases,
 * with alpha_n = (w_n - b_g) dt_n and ups_n = (a_n - b_a) dt_n:
 *   phi = sum alpha_n + 1/2 sum_{j<n} alpha_j x alpha_n                 (coning)
 *   dV  = sum ups_n + sum_n (sum_{j<n} alpha_j + alpha_n / 2) x ups_n  (rotation + sculling)
 * so that q+ = q (x) exp(phi) and v+ = v + R(q) dV + g_W T. These are the second-order
 * terms of the composition of the held-rate rotations (Baker-Campbell-Hausdorff) and of
 * the specific force integrated through them: Savage's two-sample coning and sculling
 * corrections ("Strapdown inertial navigation integration algorithm design", JGCD 21,
 * 1998) for held samples, the ones PX4's IMU down-sampler adds before its EKF. Both are
 * bilinear in the increments and the cross product of a bias with itself vanishes, so
 * the expansions in b_g and b_a below are exact: every sigma point of the time update
 * gets its own delta angle and velocity, as if it had been propagated sample by
 * sample. A single sample gives phi = alpha, dV = ups + alpha x ups / 2. */
#include "ah_est_internal.h"

#include <math.h>
#include <string.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

#define N AH_EST_N
#define NNL 9 /* leading factor rows the time update depends on nonlinearly: attitude, b_g, b_a */

static int bad_vec(const double *v, int n, double lim)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(v[i])) return AH_ERR_NONFINITE;
        if (fabs(v[i]) > lim) return AH_ERR_RANGE;
    }
    return AH_OK;
}

/* one sample (increments alpha, ups over dt; s = dt when ups counts, else 0) into the sums */
static void acc_add(ah_est_imu_acc_t *a, const double alpha[3], const double ups[3], double dt, double s)
{
    double ah[3], x[3];
    int k;
    for (k = 0; k < 3; ++k) ah[k] = a->A[k] + 0.5 * alpha[k]; /* sum_{j<n} alpha_j + alpha_n / 2 */
    ah_v3_cross(ah, ups, x);
    for (k = 0; k < 3; ++k) {
        a->Sau[k] += x[k];
        a->Vt[k] += (a->T + 0.5 * dt) * ups[k];
        a->As[k] += s * ah[k];
    }
    a->c += s * (a->T + 0.5 * dt);
    ah_v3_cross(a->A, alpha, x);
    for (k = 0; k < 3; ++k) {
        a->Cc[k] += x[k];
        a->M[k] += a->T * alpha[k] - dt * a->A[k];
        a->A[k] += alpha[k];
        a->U[k] += ups[k];
    }
    a->T += dt;
    a->Ts += s;
    a->n++;
}

/* phi(b_g) = A - T b_g + (Cc + M x b_g) / 2 */
static void acc_phi(const ah_est_imu_acc_t *a, const double bg[3], double phi[3])
{
    double mb[3];
    int k;
    ah_v3_cross(a->M, bg, mb);
    for (k = 0; k < 3; ++k) phi[k] = a->A[k] - a->T * bg[k] + 0.5 * (a->Cc[k] + mb[k]);
}

/* dV(b_a, b_g) = U - Ts b_a + Sau - b_g x Vt - As x b_a + c b_g x b_a (body frame at the start) */
static void acc_dv(const ah_est_imu_acc_t *a, const double ba[3], const double bg[3], double dv[3])
{
    double gv[3], ab[3], gb[3];
    int k;
    ah_v3_cross(bg, a->Vt, gv);
    ah_v3_cross(a->As, ba, ab);
    ah_v3_cross(bg, ba, gb);
    for (k = 0; k < 3; ++k) dv[k] = a->U[k] - a->Ts * ba[k] + a->Sau[k] - gv[k] - ab[k] + a->c * gb[k];
}

int ah_est_imu_add(ah_est_t *e, const ah_est_params_t *p, const double gyro_B[3], const double accel_B[3], double dt)
{
    double alpha[3], ups[3];
    int k, st, accel_bad, use_accel;
    if (!e || !p || !gyro_B || !accel_B) return AH_ERR_ARG;
    st = bad_vec(gyro_B, 3, p->gyro_max);
    if (st == AH_OK && !isfinite(dt)) st = AH_ERR_NONFINITE;
    if (st == AH_OK && !(dt > 0.0 && dt <= p->dt_max)) st = AH_ERR_RANGE;
    if (st == AH_OK && !(e->acc.T + dt <= p->dt_max)) st = AH_ERR_RANGE; /* the caller never updates */
    if (st != AH_OK) return ah_est_reject_input(e, AH_EST_IMU, st);
    accel_bad = bad_vec(accel_B, 3, p->accel_max) != AH_OK;

    /* a frozen accelerometer repeats its output bit for bit; real samples carry noise */
    if (accel_bad) {
        /* gyro-only propagation: the attitude on the gyro (eq 5.26), the velocity without
         * its specific force (held, with the stuck-accelerometer walk) */
        e->stats[AH_EST_IMU].invalid++;
        e->faults |= AH_EST_FAULT_IMU_INPUT | AH_EST_FAULT_ACCEL_STUCK;
    } else {
        if (accel_B[0] == e->accel_last[0] && accel_B[1] == e->accel_last[1] && accel_B[2] == e->accel_last[2]) {
            if (e->accel_same < p->stuck_samples) e->accel_same++;
        } else {
            e->accel_same = 0;
        }
        for (k = 0; k < 3; ++k) e->accel_last[k] = accel_B[k];
    }
    e->accel_stuck = p->stuck_samples > 0 && e->accel_same >= p->stuck_samples;
    if (e->accel_stuck) e->faults |= AH_EST_FAULT_ACCEL_STUCK;
    use_accel = !e->accel_stuck && !accel_bad;
    for (k = 0; k < 3; ++k) {
        alpha[k] = gyro_B[k] * dt;
        ups[k] = use_accel ? accel_B[k] * dt : 0.0;
        e->omega_hat[k] = gyro_B[k] - e->x[AH_EST_BG + k]; /* what the 1 kHz rate loop reads */
    }
    acc_add(&e->acc, alpha, ups, dt, use_accel ? dt : 0.0);
    return AH_OK;
}

/* The propagated sigma point is Y_i = A chi_i + E n_i: A the linear part of eqs
 * 5.34a,c,e-g (p += v T, theta += theta_dot T, the attitude rows zero), n_i =
 * [dtheta_i (eqs 5.25-5.27, 5.21), R(q_i) dV_i + g_W Ts (eq 5.34d)] the nonlinear
 * part, which depends on attitude, b_g and b_a only. The UT moments (eq 5.12) of Y
 * follow exactly from those of chi (mean x, covariance P) and of n: cov Y = A P A^T
 * + A C E^T + E C^T A^T + E D E^T with C = sum W (chi_i - x)(n_i - n_bar)^T and D =
 * sum W (n_i - n_bar)(n_i - n_bar)^T. Columns 9..18 of the square root leave n_i =
 * n_0, so n is evaluated at 19 points; the b_a columns 6..8 leave the start
 * attitude and b_g, hence the end attitude, at the centre's (dtheta_i = 0 exactly). */
static int nonlinear_part(ah_est_t *e, const ah_est_params_t *p, double nl[(2 * NNL + 1) * 6], double q0[4])
{
    const ah_est_imu_acc_t *ac = &e->acc;
    double R[9], E0[4], E0c[4], phi0[3], bg0[3], ba0[3];
    int npt, k;
    ah_quat_to_mat(e->q, R);
    for (k = 0; k < 3; ++k) {
        bg0[k] = e->x[AH_EST_BG + k];
        ba0[k] = e->x[AH_EST_BA + k];
    }
    acc_phi(ac, bg0, phi0);
    ah_quat_from_rotvec(phi0, E0); /* eqs 5.26 / 5.34b for the centre's biases */
    ah_quat_mul(e->q, E0, q0);
    (void)ah_quat_normalize(q0);
    ah_quat_conj(E0, E0c);
    for (npt = 0; npt < 2 * NNL + 1; ++npt) {
        int col = npt == 0 ? -1 : (npt - 1) / 2;
        double g = npt == 0 ? 0.0 : ((npt - 1) % 2 == 0 ? e->w.gamma : -e->w.gamma);
        double att[3], bg[3], ba[3], dv[3], a_W[3], *n = nl + 6 * npt;
        for (k = 0; k < 3; ++k) {
            /* factor rows 0..2 attitude, 3..5 b_g, 6..8 b_a; row r moves in columns <= r */
            att[k] = col >= 0 && k >= col ? g * e->L[k * N + col] : 0.0;
            bg[k] = bg0[k] + (col >= 0 && 3 + k >= col ? g * e->L[(3 + k) * N + col] : 0.0);
            ba[k] = ba0[k] + (col >= 0 && 6 + k >= col ? g * e->L[(6 + k) * N + col] : 0.0);
        }
        acc_dv(ac, ba, bg, dv); /* eq 5.32 and the sculling sums */
        if (col >= 0 && col < 3) {
            /* an attitude column: its own start attitude (eqs 5.22, 5.25) and biases */
            double dq[4], qi[4], phi[3], Ei[4], t[4];
            ah_quat_from_grp(att, p->grp_a, p->grp_f, dq);
            ah_quat_mul(e->q, dq, qi);
            acc_phi(ac, bg, phi);
            ah_quat_from_rotvec(phi, Ei);
            ah_quat_mul(qi, Ei, t);
            (void)ah_quat_normalize(t);
            ah_est_grp_between(q0, t, p, n); /* eqs 5.27, 5.21 */
            ah_quat_rotate(qi, dv, a_W);
        } else {
            if (col >= 3 && col < 6) {
                /* a b_g column: the centre's start attitude, its own delta angle; the
                 * relative rotation q0^-1 (x) q_i is E0^-1 (x) E_i */
                double phi[3], Ei[4], dq[4];
                acc_phi(ac, bg, phi);
                ah_quat_from_rotvec(phi, Ei);
                ah_quat_mul(E0c, Ei, dq);
                if (dq[0] < 0.0)
                    for (k = 0; k < 4; ++k) dq[k] = -dq[k];
                ah_grp_from_quat(dq, p->grp_a, p->grp_f, n);
            } else {
                n[0] = n[1] = n[2] = 0.0; /* the centre (the reference, eq 5.27) and the b_a columns */
            }
            ah_m3_mulv(R, dv, a_W);
        }
        /* eq 5.34d with the specific force of docs/conventions.md: g_W = -g z over the accelerometer's time */
        a_W[2] -= p->gravity * ac->Ts;
        for (k = 0; k < 3; ++k) n[3 + k] = a_W[k];
    }
    return AH_OK;
}

int ah_est_time_update(ah_est_t *e, const ah_est_params_t *p)
{
    static const int nrow[6] = {AH_EST_ATT, AH_EST_ATT + 1, AH_EST_ATT + 2, AH_EST_VEL, AH_EST_VEL + 1, AH_EST_VEL + 2};
    double nl[(2 * NNL + 1) * 6], nbar[6], C[N * 6], D[36], xmean[N], q0[4];
    double *P, W, T, Tn;
    int i, j, k, st, npt;
    if (!e || !p) return AH_ERR_ARG;
    if (e->acc.n == 0) return AH_OK;
    P = e->P;
    W = e->w.wi;
    T = e->acc.T;
    Tn = e->acc.T - e->acc.Ts; /* time without a usable accelerometer */

    st = ah_est_factor(e, N); /* the whole factor: P is checked positive definite here */
    if (st != AH_OK) {
        memset(&e->acc, 0, sizeof(e->acc));
        return st;
    }
    nonlinear_part(e, p, nl, q0);
    memset(&e->acc, 0, sizeof(e->acc));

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
            double *crow = C + 6 * ah_est_perm[i];
            for (k = 0; k < 6; ++k) crow[k] += l * (np_[k] - nm[k]);
        }
    }
    /* A applied to C's rows (AC), in place: attitude rows vanish, p += v T, theta += theta_dot T */
    for (k = 0; k < 6; ++k) {
        for (i = 0; i < 3; ++i) {
            C[6 * (AH_EST_ATT + i) + k] = 0.0;
            C[6 * (AH_EST_POS + i) + k] += T * C[6 * (AH_EST_VEL + i) + k];
        }
        for (i = 0; i < 2; ++i) C[6 * (AH_EST_TH + i) + k] += T * C[6 * (AH_EST_THD + i) + k];
    }
    /* mean: A x + E n_bar */
    for (i = 0; i < N; ++i) xmean[i] = e->x[i];
    for (i = 0; i < 3; ++i) {
        xmean[AH_EST_POS + i] += T * e->x[AH_EST_VEL + i];
        xmean[AH_EST_ATT + i] = nbar[i];
        xmean[AH_EST_VEL + i] += nbar[3 + i];
    }
    for (i = 0; i < 2; ++i) xmean[AH_EST_TH + i] += T * e->x[AH_EST_THD + i];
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
            P[(AH_EST_POS + i) * N + j] += T * P[(AH_EST_VEL + i) * N + j];
        }
        for (i = 0; i < 2; ++i) P[(AH_EST_TH + i) * N + j] += T * P[(AH_EST_THD + i) * N + j];
    }
    for (i = 0; i < N; ++i) {
        double *row = P + i * N;
        for (k = 0; k < 3; ++k) {
            row[AH_EST_ATT + k] = 0.0;
            row[AH_EST_POS + k] += T * row[AH_EST_VEL + k];
        }
        for (k = 0; k < 2; ++k) row[AH_EST_TH + k] += T * row[AH_EST_THD + k];
    }
    /* + A C E^T + E C^T A^T + E D E^T */
    for (i = 0; i < N; ++i)
        for (k = 0; k < 6; ++k) {
            P[i * N + nrow[k]] += C[6 * i + k];
            P[nrow[k] * N + i] += C[6 * i + k];
        }
    for (k = 0; k < 6; ++k)
        for (j = 0; j < 6; ++j) P[nrow[k] * N + nrow[j]] += D[6 * k + j];

    /* eq 5.14 with the discretized densities of eqs 3.87-3.90 over the interval */
    for (k = 0; k < 3; ++k) {
        double qa = p->accel_noise_density * p->accel_noise_density * T;
        qa += p->stuck_accel_walk * p->stuck_accel_walk * Tn;
        P[(AH_EST_ATT + k) * (N + 1)] += p->gyro_noise_density * p->gyro_noise_density * T;
        P[(AH_EST_VEL + k) * (N + 1)] += qa;
        P[(AH_EST_BA + k) * (N + 1)] += p->accel_bias_walk * p->accel_bias_walk * T;
        P[(AH_EST_BG + k) * (N + 1)] += p->gyro_bias_walk * p->gyro_bias_walk * T;
    }
    for (k = 0; k < 2; ++k) P[(AH_EST_THD + k) * (N + 1)] += p->joint_rate_walk * p->joint_rate_walk * T;
    ah_symmetrize(P, N); /* rounding-level asymmetry of A P A^T */

    /* the centre point carries the quaternion; the mean error is folded in (eq 5.30) */
    st = ah_est_commit(e, p, q0, xmean, AH_EST_IMU);
    if (st != AH_OK) return st;
    e->time += T;
    if (p->cam_timeout > 0.0 && e->time - e->camera_time > p->cam_timeout) e->faults |= AH_EST_FAULT_CAM_TIMEOUT;
    return AH_OK;
}

int ah_est_predict(ah_est_t *e, const ah_est_params_t *p, const double gyro_B[3], const double accel_B[3], double dt)
{
    int st = ah_est_imu_add(e, p, gyro_B, accel_B, dt);
    if (st != AH_OK) return st;
    return ah_est_time_update(e, p);
}
