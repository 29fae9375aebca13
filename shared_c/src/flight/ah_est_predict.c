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
#define NDEV 13 /* the centre and the points of the attitude and b_g columns */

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

static void cross3(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* dV(b_a, b_g) = U - Ts b_a + Sau - b_g x Vt - As x b_a + c b_g x b_a (body frame at the
 * start), with gv = b_g x Vt given: the centre and the b_a columns share b_g, so
 * theirs is formed once */
static void acc_dv_gv(const ah_est_imu_acc_t *a, const double ba[3], const double bg[3], const double gv[3],
                      double dv[3])
{
    double ab[3], gb[3];
    int k;
    cross3(a->As, ba, ab);
    cross3(bg, ba, gb);
    for (k = 0; k < 3; ++k) dv[k] = a->U[k] - a->Ts * ba[k] + a->Sau[k] - gv[k] - ab[k] + a->c * gb[k];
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
static void nonlinear_part(ah_est_t *e, const ah_est_params_t *p, double nl[(2 * NNL + 1) * 6], double q0[4])
{
    const ah_est_imu_acc_t *ac = &e->acc;
    double R[9], E0[4], E0c[4], phi0[3], bg0[3], ba0[3], gv0[3], wcb[3], aw0[3], rjd[3] = {0.0, 0.0, 0.0};
    const double gTs = p->gravity * ac->Ts;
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
    cross3(bg0, ac->Vt, gv0);
    for (k = 0; k < 3; ++k) wcb[k] = ac->As[k] - ac->c * bg0[k];
    for (npt = 0; npt < 2 * NNL + 1; ++npt) {
        const int col = npt == 0 ? -1 : (npt - 1) / 2;
        const double g = npt == 0 ? 0.0 : ((npt - 1) % 2 == 0 ? e->w.gamma : -e->w.gamma);
        double bg[3], ba[3], dv[3], a_W[3], *n = nl + 6 * npt;
        /* factor rows 0..2 attitude, 3..5 b_g, 6..8 b_a; row r moves in columns <= r */
        if (col < 6)
            for (k = 0; k < 3; ++k) ba[k] = ba0[k] + (col >= 0 ? g * e->L[(6 + k) * N + col] : 0.0);
        if (col < 3 || col >= 6) {
            n[0] = n[1] = n[2] = 0.0; /* the centre (the reference, eq 5.27) and the b_a columns */
            if (col < 0) {
                acc_dv_gv(ac, ba, bg0, gv0, dv); /* eq 5.32 and the sculling sums */
                ah_m3_mulv(R, dv, aw0);
                for (k = 0; k < 3; ++k) a_W[k] = aw0[k];
            } else if (col >= 6) {
                /* a b_a column: at the centre's b_g, dV is affine in b_a (the expansion
                 * above), dV(b_a0 + d) = dV_0 + J d with J d = -Ts d - (As - c b_g0) x d, so
                 * the pair is a_W0 +- R J d, d = gamma l_col: one evaluation for both */
                if (g > 0.0) {
                    double d[3], jd[3];
                    for (k = 0; k < 3; ++k) d[k] = 6 + k >= col ? g * e->L[(6 + k) * N + col] : 0.0;
                    cross3(wcb, d, jd);
                    for (k = 0; k < 3; ++k) jd[k] = -ac->Ts * d[k] - jd[k];
                    ah_m3_mulv(R, jd, rjd);
                }
                for (k = 0; k < 3; ++k) a_W[k] = g > 0.0 ? aw0[k] + rjd[k] : aw0[k] - rjd[k];
            } else {
                /* an attitude column: its own start attitude (eqs 5.22, 5.25) and biases */
                double att[3], gv[3], dq[4], qi[4], phi[3], Ei[4], t[4];
                for (k = 0; k < 3; ++k) {
                    att[k] = k >= col ? g * e->L[k * N + col] : 0.0;
                    bg[k] = bg0[k] + g * e->L[(3 + k) * N + col];
                }
                cross3(bg, ac->Vt, gv);
                acc_dv_gv(ac, ba, bg, gv, dv);
                ah_quat_from_grp(att, p->grp_a, p->grp_f, dq);
                ah_quat_mul(e->q, dq, qi);
                acc_phi(ac, bg, phi);
                ah_quat_from_rotvec(phi, Ei);
                ah_quat_mul(qi, Ei, t);
                (void)ah_quat_normalize(t);
                ah_est_grp_between(q0, t, p, n); /* eqs 5.27, 5.21 */
                ah_quat_rotate(qi, dv, a_W);
            }
        } else {
            /* a b_g column: the centre's start attitude, its own delta angle; the
             * relative rotation q0^-1 (x) q_i is E0^-1 (x) E_i */
            double gv[3], phi[3], Ei[4], dq[4];
            for (k = 0; k < 3; ++k) bg[k] = bg0[k];
            for (k = col - 3; k < 3; ++k) bg[k] += g * e->L[(3 + k) * N + col];
            cross3(bg, ac->Vt, gv);
            acc_dv_gv(ac, ba, bg, gv, dv);
            acc_phi(ac, bg, phi);
            ah_quat_from_rotvec(phi, Ei);
            ah_quat_mul(E0c, Ei, dq);
            if (dq[0] < 0.0)
                for (k = 0; k < 4; ++k) dq[k] = -dq[k];
            ah_grp_from_quat(dq, p->grp_a, p->grp_f, n);
            ah_m3_mulv(R, dv, a_W);
        }
        /* eq 5.34d with the specific force of docs/conventions.md: g_W = -g z over the accelerometer's time */
        a_W[2] -= gTs;
        for (k = 0; k < 3; ++k) n[3 + k] = a_W[k];
    }
}

/* Whether this time update factors all of P (the positive-definiteness check: a
 * failing P is repaired, ah_est_factor) or only the NNL columns its sigma points use
 * (their leading block checked). The whole factor runs on every FULL_EVERY-th accepted
 * update and whenever a diagonal entry of P is not positive and finite (a cheap
 * necessary condition); every camera frame factors all of P as well. */
#define FULL_EVERY 8
static int full_check_due(const ah_est_t *e)
{
    int i;
    if (e->stats[AH_EST_IMU].accepted % FULL_EVERY == 0) return 1;
    for (i = 0; i < N; ++i)
        if (!(e->P[i * (N + 1)] > 0.0) || !isfinite(e->P[i * (N + 1)])) return 1;
    return 0;
}

/* P <- A P A^T + A C E^T + E C^T A^T + E D E^T, each pair computed once and written to
 * both halves: every writer of P keeps it exactly symmetric, and so does this. AC is C
 * with A applied (its attitude rows zero); E puts n's rows at nrow. */
static void propagate_cov(double *P, double T, const double *AC, const double *D)
{
    static const int nrow[6] = {AH_EST_ATT, AH_EST_ATT + 1, AH_EST_ATT + 2, AH_EST_VEL, AH_EST_VEL + 1, AH_EST_VEL + 2};
    /* the rows A changes (p, theta) and the rows they take T times (v, theta_dot) */
    static const int lr[5] = {AH_EST_POS, AH_EST_POS + 1, AH_EST_POS + 2, AH_EST_TH, AH_EST_TH + 1};
    static const int ls[5] = {AH_EST_VEL, AH_EST_VEL + 1, AH_EST_VEL + 2, AH_EST_THD, AH_EST_THD + 1};
    static const signed char in_n[N] = {0, 1, 2, -1, -1, -1, 3, 4, 5, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};
    static const signed char in_l[N] = {-1, -1, -1, 0, 1, 2, -1, -1, -1, 3, 4, -1, -1, -1, -1, -1, -1, -1, -1};
    int a, b, i, k;
    /* (A P) rows p and theta */
    for (a = 0; a < 5; ++a) {
        double *r = P + lr[a] * N;
        const double *s = P + ls[a] * N;
        for (i = 0; i < N; ++i) r[i] += T * s[i];
    }
    /* their columns: (A P A^T)_ic = (A P)_ci for a row i A keeps, and within the block */
    for (i = 0; i < N; ++i) {
        double *row = P + i * N;
        if (in_l[i] >= 0) continue;
        row[AH_EST_POS] = P[AH_EST_POS * N + i];
        row[AH_EST_POS + 1] = P[(AH_EST_POS + 1) * N + i];
        row[AH_EST_POS + 2] = P[(AH_EST_POS + 2) * N + i];
        row[AH_EST_TH] = P[AH_EST_TH * N + i];
        row[AH_EST_TH + 1] = P[(AH_EST_TH + 1) * N + i];
    }
    for (a = 0; a < 5; ++a)
        for (b = 0; b <= a; ++b) {
            const double v = P[lr[a] * N + lr[b]] + T * P[lr[a] * N + ls[b]];
            P[lr[a] * N + lr[b]] = P[lr[b] * N + lr[a]] = v;
        }
    /* + A C E^T + E C^T A^T off the nrow block, then that block with E D E^T; the
     * attitude rows and columns of A P A^T are zero (so are A's attitude rows), and
     * every one of their entries is written here */
    for (i = 0; i < N; ++i) {
        double *row = P + i * N;
        const double *ac = AC + 6 * i;
        if (in_n[i] >= 0) continue;
        for (k = 0; k < 3; ++k) {
            row[AH_EST_ATT + k] = P[(AH_EST_ATT + k) * N + i] = ac[k]; /* (A P A^T) is zero there */
            row[AH_EST_VEL + k] = P[(AH_EST_VEL + k) * N + i] = row[AH_EST_VEL + k] + ac[3 + k];
        }
    }
    for (a = 0; a < 6; ++a)
        for (b = 0; b <= a; ++b) {
            const double apa = a >= 3 && b >= 3 ? P[nrow[a] * N + nrow[b]] : 0.0;
            const double v = apa + AC[6 * nrow[a] + b] + AC[6 * nrow[b] + a] + D[6 * a + b];
            P[nrow[a] * N + nrow[b]] = P[nrow[b] * N + nrow[a]] = v;
        }
}

int ah_est_time_update(ah_est_t *e, const ah_est_params_t *p)
{
    double nl[(2 * NNL + 1) * 6], nbar[6], C[N * 6], D[36], dn[NNL * 6], dev[NDEV * 6], wdev[NDEV * 6], hba[9];
    double xmean[N], q0[4];
    double *P, W, T, Tn, wc0, wg;
    int i, j, k, st, npt;
    if (!e || !p) return AH_ERR_ARG;
    if (e->acc.n == 0) return AH_OK;
    P = e->P;
    W = e->w.wi;
    T = e->acc.T;
    Tn = e->acc.T - e->acc.Ts; /* time without a usable accelerometer */

    /* the leading NNL columns are the same numbers bit for bit either way */
    st = ah_est_factor(e, full_check_due(e) ? N : NNL);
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
    /* D = sum W_c (n_i - n_bar)(n_i - n_bar)^T, lower triangle, each entry one sum over
     * the points. A +- pair adds W (d+ d+^T + d- d-^T) = 2 W (s s^T + h h^T) with s its
     * mean deviation and h = (n+ - n-) / 2; for a b_a column s is the centre's deviation
     * (its pair is n_0 +- (0, R J d), nonlinear_part) and h has no attitude part, so those
     * three pairs add 6 W to the centre's weight and 2 W h h^T to the velocity block */
    wc0 = e->w.wc0 + 2.0 * (N - NNL) * W;
    for (npt = 0; npt < NDEV; ++npt) {
        const double wk = npt == 0 ? wc0 + 6.0 * W : W;
        for (k = 0; k < 6; ++k) {
            dev[6 * npt + k] = nl[6 * npt + k] - nbar[k];
            wdev[6 * npt + k] = wk * dev[6 * npt + k];
        }
    }
    for (j = 6; j < NNL; ++j)
        for (k = 0; k < 3; ++k) hba[3 * (j - 6) + k] = 0.5 * (nl[6 * (1 + 2 * j) + 3 + k] - nl[6 * (2 + 2 * j) + 3 + k]);
    for (k = 0; k < 6; ++k)
        for (j = 0; j <= k; ++j) {
            double acc = 0.0;
            for (npt = 0; npt < NDEV; ++npt) acc += wdev[6 * npt + k] * dev[6 * npt + j];
            if (j >= 3)
                for (npt = 0; npt < 3; ++npt) acc += 2.0 * W * hba[3 * npt + k - 3] * hba[3 * npt + j - 3];
            D[6 * k + j] = D[6 * j + k] = acc;
        }
    /* C = sum W (chi_i - x)(n_i - n_bar)^T = W gamma sum_j l_j (n_j+ - n_j-)^T, j < 9, row
     * by row; the attitude rows are skipped (A zeroes them) and so are rows of L that are
     * zero in these columns (the joints, uncoupled from the body) */
    for (j = 0; j < NNL; ++j)
        for (k = 0; k < 6; ++k) dn[6 * j + k] = nl[6 * (1 + 2 * j) + k] - nl[6 * (2 + 2 * j) + k];
    wg = W * e->w.gamma;
    for (k = 0; k < N * 6; ++k) C[k] = 0.0;
    for (i = 3; i < N; ++i) {
        const double *li = e->L + i * N;
        double *crow = C + 6 * ah_est_perm[i];
        const int top = i < NNL ? i : NNL - 1;
        for (j = 0; j <= top; ++j) {
            const double l = wg * li[j];
            if (l == 0.0) continue;
            for (k = 0; k < 6; ++k) crow[k] += l * dn[6 * j + k];
        }
    }
    /* A applied to C's rows (AC), in place: p += v T, theta += theta_dot T */
    for (k = 0; k < 6; ++k) {
        for (i = 0; i < 3; ++i) C[6 * (AH_EST_POS + i) + k] += T * C[6 * (AH_EST_VEL + i) + k];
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
    /* every input of the covariance below is now known: check before P is touched (a
     * non-finite n_i makes n_bar, a part of xmean, non-finite: the weights are positive) */
    if (!ah_all_finite(xmean, N) || !ah_all_finite(q0, 4) || !ah_all_finite(D, 36)) {
        e->faults |= AH_EST_FAULT_NUMERIC;
        return AH_ERR_NONFINITE;
    }
    propagate_cov(P, T, C, D);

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
