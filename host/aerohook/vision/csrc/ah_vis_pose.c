/* ah_vis_pose: the pose decisions after IPPE (detect.py, vehicle_pose.py document the rules). */
#include "ah_vis.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define SQRT2 1.4142135623730951
#define DEG5 0.08726646259971647

static void copy7(double d[7], const double s[7]) { memcpy(d, s, 7 * sizeof(double)); }

void ah_vis_choose(const ah_vis_choice_cfg_t *cfg, int nsol, const double sol[][7], const double *prior,
                   double tol, double out[2][7], int flags[4])
{
    double sols[2][7], tmp[7];
    int k, nv = 0, amb, by_prior = 0;
    for (k = 0; k < nsol && k < 2; k++) {
        if (sol[k][5] > 0.0) { /* in front of the camera */
            copy7(sols[nv], sol[k]);
            sols[nv][6] *= SQRT2; /* OpenCV's RMS over the 2N coordinates x sqrt 2 = RMS corner distance */
            nv++;
        }
    }
    for (k = 0; k < 7; k++)
        out[1][k] = NAN;
    if (nv == 0) {
        for (k = 0; k < 6; k++)
            out[0][k] = 0.0;
        out[0][6] = INFINITY;
        flags[0] = 0, flags[1] = 1, flags[2] = 0, flags[3] = 0;
        return;
    }
    if (nv == 2 && sols[1][6] < sols[0][6]) {
        copy7(tmp, sols[0]);
        copy7(sols[0], sols[1]);
        copy7(sols[1], tmp);
    }
    amb = nv == 2 && sols[1][6] <= cfg->ambiguity_ratio * sols[0][6] + cfg->ambiguity_margin_px;
    if (prior && nv == 2) {
        double Rb[9], Ra[9], a_best, a_alt;
        ah_vis_rodrigues(sols[0], Rb, NULL);
        ah_vis_rodrigues(sols[1], Ra, NULL);
        a_best = ah_vis_rotation_angle(prior, Rb);
        a_alt = ah_vis_rotation_angle(prior, Ra);
        if (amb) {
            int swap = !(a_best <= a_alt);
            double a_near = swap ? a_alt : a_best, a_far = swap ? a_best : a_alt;
            /* the prior decides only when it is close to one and clearly away from the other; or, nearly
             * frontal, when both are near it and a few degrees apart (either is harmless: the nearer one) */
            if ((a_near < tol && a_far > a_near + tol) ||
                (a_far < tol && ah_vis_rotation_angle(Rb, Ra) < cfg->harmless)) {
                if (swap) {
                    copy7(tmp, sols[0]);
                    copy7(sols[0], sols[1]);
                    copy7(sols[1], tmp);
                }
                amb = 0;
                by_prior = 1;
            }
        } else if (a_best > 3.0 * tol && a_alt < tol) {
            amb = 1; /* the image and the prior disagree: trust neither */
        }
    }
    copy7(out[0], sols[0]);
    if (nv == 2)
        copy7(out[1], sols[1]);
    flags[0] = nv;
    flags[1] = amb;
    flags[2] = by_prior;
    flags[3] = sols[0][6] <= cfg->max_reproj_px;
}

/* sum of squared residuals at (r, t); A = J^T J, g = J^T res when A is not NULL; -1 for a point behind the camera */
static int normal_eq(const ah_vis_cam_t *c, long N, const double *obj, const double *img, const double x[6],
                     double *cost, double A[36], double g[6])
{
    double R[9], dR[27], uv[2], J[12];
    long i;
    int a, b;
    ah_vis_rodrigues(x, R, A ? dR : NULL);
    *cost = 0.0;
    if (A) {
        memset(A, 0, 36 * sizeof(double));
        memset(g, 0, 6 * sizeof(double));
    }
    for (i = 0; i < N; i++) {
        double e[2];
        if (ah_vis_project(c, R, dR, x + 3, obj + 3 * i, uv, A ? J : NULL) != 0)
            return -1;
        e[0] = uv[0] - img[2 * i];
        e[1] = uv[1] - img[2 * i + 1];
        *cost += e[0] * e[0] + e[1] * e[1];
        if (A) {
            for (a = 0; a < 6; a++) {
                g[a] += J[a] * e[0] + J[6 + a] * e[1];
                for (b = a; b < 6; b++)
                    A[6 * a + b] += J[a] * J[b] + J[6 + a] * J[6 + b];
            }
        }
    }
    if (A)
        for (a = 0; a < 6; a++)
            for (b = 0; b < a; b++)
                A[6 * a + b] = A[6 * b + a];
    return 0;
}

/* solve A x = b (6 x 6) by Gauss-Jordan with partial pivoting; inv (the inverse) instead when b is NULL.
 * Returns 0, -1 for a singular matrix (a pivot under DBL_EPSILON, as OpenCV's LU decides). */
static int solve6(const double Ain[36], const double *b, double *x)
{
    double M[6][12];
    int i, j, k, w = b ? 7 : 12;
    for (i = 0; i < 6; i++) {
        for (j = 0; j < 6; j++)
            M[i][j] = Ain[6 * i + j];
        if (b)
            M[i][6] = b[i];
        else
            for (j = 0; j < 6; j++)
                M[i][6 + j] = i == j ? 1.0 : 0.0;
    }
    for (k = 0; k < 6; k++) {
        int p = k;
        for (i = k + 1; i < 6; i++)
            if (fabs(M[i][k]) > fabs(M[p][k]))
                p = i;
        if (!(fabs(M[p][k]) > DBL_EPSILON))
            return -1;
        if (p != k)
            for (j = 0; j < w; j++) {
                double t = M[k][j];
                M[k][j] = M[p][j];
                M[p][j] = t;
            }
        for (i = 0; i < 6; i++) {
            double f;
            if (i == k)
                continue;
            f = M[i][k] / M[k][k];
            for (j = k; j < w; j++)
                M[i][j] -= f * M[k][j];
        }
    }
    for (i = 0; i < 6; i++)
        for (j = 6; j < w; j++)
            x[(w - 6 == 1) ? i : 6 * i + (j - 6)] = M[i][j] / M[i][i];
    return 0;
}

/* Levenberg-Marquardt on the reprojection error from x (in place); returns the final cost or -1 */
static double refine_lm(const ah_vis_cam_t *c, long N, const double *obj, const double *img, double x[6])
{
    double A[36], g[6], cost, lambda = 1e-3;
    int it, k;
    if (normal_eq(c, N, obj, img, x, &cost, A, g) != 0)
        return -1.0;
    for (it = 0; it < 50 && lambda <= 1e12; it++) {
        double Ad[36], rhs[6], dx[6], xn[6], An[36], gn[6], cn, step = 0.0, size = 0.0;
        memcpy(Ad, A, sizeof Ad);
        for (k = 0; k < 6; k++) { /* (A + lambda diag A) dx = -g */
            Ad[7 * k] += lambda * (A[7 * k] > 1e-12 ? A[7 * k] : 1e-12);
            rhs[k] = -g[k];
        }
        if (solve6(Ad, rhs, dx) != 0) {
            lambda *= 10.0;
            continue;
        }
        for (k = 0; k < 6; k++) {
            xn[k] = x[k] + dx[k];
            step += dx[k] * dx[k];
            size += x[k] * x[k];
        }
        if (normal_eq(c, N, obj, img, xn, &cn, An, gn) != 0 || cn > cost) {
            if (step <= 1e-20 * (1.0 + size))
                break; /* at the minimum: only rounding is left */
            lambda *= 10.0; /* worse (or a corner behind the camera): a shorter, steeper step */
            continue;
        }
        memcpy(x, xn, sizeof xn);
        memcpy(A, An, sizeof An);
        memcpy(g, gn, sizeof gn);
        lambda = lambda * 0.1 > 1e-12 ? lambda * 0.1 : 1e-12;
        if (step <= 1e-20 * (1.0 + size) || cost - cn <= 1e-14 * cost) {
            cost = cn;
            break; /* converged: a step of 1e-10 (rad, m) or no decrease left */
        }
        cost = cn;
    }
    return cost;
}

/* sigma^2 (J^T J)^-1, sigma the residuals' standard deviation, never under sigma_floor */
static void covariance(const double A[36], double cost, long N, double sigma_floor, double cov[36])
{
    double dof = 2.0 * N - 6.0 > 2.0 ? 2.0 * N - 6.0 : 2.0, sigma = sqrt(cost / dof), inv[36];
    int k;
    sigma = sigma > sigma_floor ? sigma : sigma_floor;
    if (solve6(A, NULL, inv) != 0) {
        for (k = 0; k < 36; k++)
            cov[k] = INFINITY;
        return;
    }
    for (k = 0; k < 36; k++)
        cov[k] = sigma * sigma * inv[k];
}

/* T_CF = T_CM T_FM^-1 */
static void to_frame(const double s[18], double x[6])
{
    double R_CM[9], R[9];
    const double *R_FM = s + 6, *t_FM = s + 15;
    int i, j;
    ah_vis_rodrigues(s, R_CM, NULL);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) /* R_CM R_FM^T */
            R[3 * i + j] = R_CM[3 * i] * R_FM[3 * j] + R_CM[3 * i + 1] * R_FM[3 * j + 1] + R_CM[3 * i + 2] * R_FM[3 * j + 2];
    ah_vis_rotvec(R, x);
    for (i = 0; i < 3; i++)
        x[3 + i] = s[3 + i] - (R[3 * i] * t_FM[0] + R[3 * i + 1] * t_FM[1] + R[3 * i + 2] * t_FM[2]);
}

int ah_vis_rigid(const ah_vis_cam_t *c, long N, const double *obj, const double *img, int nstart,
                 const double starts[][18], int refine, double ratio, double margin, double sigma_floor,
                 ah_vis_rigid_t *res)
{
    double xs[AH_VIS_MAX_STARTS][6], err[AH_VIS_MAX_STARTS], Rs[AH_VIS_MAX_STARTS][9], A[36], g[6], cost;
    int s, nc = 0, best = -1;
    if (nstart > AH_VIS_MAX_STARTS)
        nstart = AH_VIS_MAX_STARTS;
    for (s = 0; s < (refine ? nstart : (nstart > 0 ? 1 : 0)); s++) {
        double *x = xs[nc];
        to_frame(starts[s], x);
        cost = refine ? refine_lm(c, N, obj, img, x) : 0.0;
        if (cost < 0.0 || normal_eq(c, N, obj, img, x, &cost, NULL, NULL) != 0)
            continue; /* a corner behind the camera */
        err[nc] = sqrt(cost / (double)N);
        ah_vis_rodrigues(x, Rs[nc], NULL);
        if (best < 0 || err[nc] < err[best])
            best = nc;
        nc++;
    }
    if (best < 0)
        return -1;
    res->ambiguous = 0;
    for (s = 0; s < nc; s++) /* another minimum, another attitude, nearly as good */
        if (s != best && ah_vis_rotation_angle(Rs[best], Rs[s]) > DEG5 && err[s] <= ratio * err[best] + margin)
            res->ambiguous = 1;
    memcpy(res->rvec, xs[best], 3 * sizeof(double));
    memcpy(res->tvec, xs[best] + 3, 3 * sizeof(double));
    res->reproj_px = err[best];
    normal_eq(c, N, obj, img, xs[best], &cost, A, g);
    covariance(A, cost, N, sigma_floor, res->cov6);
    return 0;
}

static const double W_[9] = {0, 1, 0, 1, 0, 0, 0, 0, -1}; /* ENU <-> NED */

static void mul3(const double *A, int ta, const double *B, int tb, double *C)
{
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            double s = 0.0;
            for (k = 0; k < 3; k++)
                s += (ta ? A[3 * k + i] : A[3 * i + k]) * (tb ? B[3 * j + k] : B[3 * k + j]);
            C[3 * i + j] = s;
        }
}

void ah_vis_body(const double rvec[3], const double tvec[3], const double cov6[36], const double R_BC[9],
                 const double p_B[3], double p_W[3], double R_WB[9], double cov_ned[36], double J[36])
{
    double R_CW[9], D[27], Rbb[9], v[3], tv[3], Rn[9], T[9], JC[36], B[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
    int i, j, k;
    ah_vis_rodrigues(rvec, R_CW, D);
    mul3(R_BC, 1, B, 0, Rbb);                     /* R_BC^T B (FRD of the body from the camera) */
    for (i = 0; i < 3; i++) {
        v[i] = R_BC[i] * p_B[0] + R_BC[3 + i] * p_B[1] + R_BC[6 + i] * p_B[2]; /* R_BC^T p_B */
        tv[i] = tvec[i] + v[i];
    }
    for (i = 0; i < 3; i++) /* p_W = -R_WC (t + R_BC^T p_B) */
        p_W[i] = -(R_CW[i] * tv[0] + R_CW[3 + i] * tv[1] + R_CW[6 + i] * tv[2]);
    mul3(R_CW, 1, R_BC, 1, R_WB);                 /* R_WC R_BC^T */
    mul3(R_CW, 1, Rbb, 0, T);
    mul3(W_, 0, T, 0, Rn);                        /* W R_WB B: the FRD attitude in NED */
    memset(J, 0, 36 * sizeof(double));
    for (k = 0; k < 3; k++) {
        const double *Dk = D + 9 * k;             /* dR_CW/drvec_k; dR_WC/drvec_k = Dk^T */
        double dp[3], dRn[9];
        for (i = 0; i < 3; i++)
            dp[i] = -(Dk[i] * tv[0] + Dk[3 + i] * tv[1] + Dk[6 + i] * tv[2]);
        for (i = 0; i < 3; i++)
            J[6 * i + k] = W_[3 * i] * dp[0] + W_[3 * i + 1] * dp[1] + W_[3 * i + 2] * dp[2];
        mul3(Dk, 1, Rbb, 0, T);
        mul3(W_, 0, T, 0, dRn);
        /* roll = atan2(Rn21, Rn22), pitch = -asin(Rn20), yaw = atan2(Rn10, Rn00) */
        J[18 + k] = (Rn[8] * dRn[7] - Rn[7] * dRn[8]) / (Rn[7] * Rn[7] + Rn[8] * Rn[8]);
        J[24 + k] = dRn[6] / -sqrt(1.0 - Rn[6] * Rn[6] > 1e-18 ? 1.0 - Rn[6] * Rn[6] : 1e-18);
        J[30 + k] = (Rn[0] * dRn[3] - Rn[3] * dRn[0]) / (Rn[0] * Rn[0] + Rn[3] * Rn[3]);
    }
    for (i = 0; i < 3; i++) /* d p_W / d t = -W R_WC */
        for (j = 0; j < 3; j++)
            J[6 * i + 3 + j] = -(W_[3 * i] * R_CW[3 * j] + W_[3 * i + 1] * R_CW[3 * j + 1] + W_[3 * i + 2] * R_CW[3 * j + 2]);
    for (i = 0; i < 6; i++) /* J cov6 */
        for (j = 0; j < 6; j++) {
            double s = 0.0;
            for (k = 0; k < 6; k++)
                s += J[6 * i + k] * cov6[6 * k + j];
            JC[6 * i + j] = s;
        }
    for (i = 0; i < 6; i++) /* (J cov6) J^T, symmetrised */
        for (j = 0; j < 6; j++) {
            double s = 0.0;
            for (k = 0; k < 6; k++)
                s += JC[6 * i + k] * J[6 * j + k];
            cov_ned[6 * i + j] = s;
        }
    for (i = 0; i < 6; i++)
        for (j = 0; j < i; j++)
            cov_ned[6 * i + j] = cov_ned[6 * j + i] = 0.5 * (cov_ned[6 * i + j] + cov_ned[6 * j + i]);
}
