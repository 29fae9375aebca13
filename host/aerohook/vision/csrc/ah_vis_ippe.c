/* ah_vis_ippe: both poses of a square marker, IPPE (Collins & Bartoli, "Infinitesimal Plane-based
 * Pose Estimation", IJCV 2014), as OpenCV's solvePnPGeneric(SOLVEPNP_IPPE_SQUARE) computes them:
 * the corners undistorted to the ideal image, the homography of the square onto them, its
 * Jacobian at the square's centre, the two rotations it admits (paper, section 4), each one's
 * translation by linear least squares, and each pose's reprojection error in pixels with the
 * lens distortion (OpenCV's reprojectionError convention: RMS over the 2N coordinates).
 *
 * Why not cv2.solvePnPGeneric: called once per marker straight after detectMarkers it costs about
 * 60 us (21 us with warm caches) of argument conversion and matrix allocation around a few hundred
 * flops; here all markers of a frame are one call. */
#include "ah_vis.h"

#include <math.h>

/* H (3 x 3, H[8] = 1) with H (X, Y, 1) ~ (x, y, 1) for the four corners of the square of half side
 * h in OpenCV's order ((-h, h), (h, h), (h, -h), (-h, -h)); the 8 x 8 direct linear system solved by
 * Gaussian elimination with partial pivoting. Returns -1 for a degenerate quadrilateral. */
static int square_homography(double h, const double x[4][2], double H[9])
{
    static const double S[4][2] = {{-1.0, 1.0}, {1.0, 1.0}, {1.0, -1.0}, {-1.0, -1.0}};
    double A[8][9];
    int i, j, k;
    for (i = 0; i < 4; i++) {
        double X = S[i][0] * h, Y = S[i][1] * h, u = x[i][0], v = x[i][1];
        double r0[9] = {X, Y, 1.0, 0.0, 0.0, 0.0, -u * X, -u * Y, u};
        double r1[9] = {0.0, 0.0, 0.0, X, Y, 1.0, -v * X, -v * Y, v};
        for (j = 0; j < 9; j++) {
            A[2 * i][j] = r0[j];
            A[2 * i + 1][j] = r1[j];
        }
    }
    for (k = 0; k < 8; k++) {
        int p = k;
        for (i = k + 1; i < 8; i++)
            if (fabs(A[i][k]) > fabs(A[p][k]))
                p = i;
        if (!(fabs(A[p][k]) > 1e-15))
            return -1;
        if (p != k)
            for (j = 0; j < 9; j++) {
                double t = A[k][j];
                A[k][j] = A[p][j];
                A[p][j] = t;
            }
        for (i = k + 1; i < 8; i++) {
            double f = A[i][k] / A[k][k];
            for (j = k; j < 9; j++)
                A[i][j] -= f * A[k][j];
        }
    }
    for (k = 7; k >= 0; k--) {
        double s = A[k][8];
        for (j = k + 1; j < 8; j++)
            s -= A[k][j] * H[j];
        H[k] = s / A[k][k];
    }
    H[8] = 1.0;
    return 0;
}

static double det3(const double M[9])
{
    return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

/* the translation of rotation R that best fits the ideal points x of the square's corners P
 * (z = 0): x (r_z + t_z) = r_x + t_x, y (r_z + t_z) = r_y + t_y in least squares */
static int translation(const double R[9], const double P[4][2], const double x[4][2], double t[3])
{
    double N[9] = {0}, b[3] = {0}, det;
    int i;
    for (i = 0; i < 4; i++) {
        double rx = R[0] * P[i][0] + R[1] * P[i][1], ry = R[3] * P[i][0] + R[4] * P[i][1];
        double rz = R[6] * P[i][0] + R[7] * P[i][1], u = x[i][0], v = x[i][1];
        double bu = u * rz - rx, bv = v * rz - ry; /* rows (1, 0, -u) and (0, 1, -v) */
        N[0] += 1.0;
        N[2] -= u;
        N[4] += 1.0;
        N[5] -= v;
        N[8] += u * u + v * v;
        b[0] += bu;
        b[1] += bv;
        b[2] -= u * bu + v * bv;
    }
    N[6] = N[2];
    N[7] = N[5];
    det = det3(N);
    if (!(fabs(det) > 1e-300))
        return -1;
    for (i = 0; i < 3; i++) { /* Cramer's rule: column i replaced by b */
        double M[9];
        int k;
        for (k = 0; k < 9; k++)
            M[k] = (k % 3 == i) ? b[k / 3] : N[k];
        t[i] = det3(M) / det;
    }
    return 0;
}

int ah_vis_ippe_square(const ah_vis_cam_t *c, const double corners[8], double size, double sol[2][7])
{
    double x[4][2], P[4][2], H[9], J[4], p, q, nv, ax, ay, az, d, Rv[9], B[4], Binv[4], dt, A[4];
    double s00, s01, s11, gamma, r[4], b0, b1, R[2][9];
    int i, k, s;
    const double h = 0.5 * size;
    for (i = 0; i < 4; i++)
        ah_vis_undistort(c, corners[2 * i], corners[2 * i + 1], &x[i][0], &x[i][1]);
    P[0][0] = -h, P[0][1] = h, P[1][0] = h, P[1][1] = h, P[2][0] = h, P[2][1] = -h, P[3][0] = -h, P[3][1] = -h;
    if (square_homography(h, (const double(*)[2])x, H) != 0)
        return 0;
    /* the homography's Jacobian at the square's centre and the centre's image v = (p, q) */
    J[0] = H[0] - H[6] * H[2];
    J[1] = H[1] - H[7] * H[2];
    J[2] = H[3] - H[6] * H[5];
    J[3] = H[4] - H[7] * H[5];
    p = H[2];
    q = H[5];
    /* Rv: the rotation taking the optical axis onto the ray through v */
    nv = sqrt(p * p + q * q + 1.0);
    ax = p / nv, ay = q / nv, az = 1.0 / nv, d = 1.0 / (1.0 + az);
    Rv[0] = 1.0 - ax * ax * d, Rv[1] = -ax * ay * d, Rv[2] = ax;
    Rv[3] = -ax * ay * d, Rv[4] = 1.0 - ay * ay * d, Rv[5] = ay;
    Rv[6] = -ax, Rv[7] = -ay, Rv[8] = 1.0 - (ax * ax + ay * ay) * d;
    /* A = B^-1 J, B = [I | -v] Rv[:, 0:2]; the rotation's upper 2 x 2 is A over its largest singular value */
    B[0] = Rv[0] - p * Rv[6], B[1] = Rv[1] - p * Rv[7], B[2] = Rv[3] - q * Rv[6], B[3] = Rv[4] - q * Rv[7];
    dt = B[0] * B[3] - B[1] * B[2];
    if (!(fabs(dt) > 1e-300))
        return 0;
    Binv[0] = B[3] / dt, Binv[1] = -B[1] / dt, Binv[2] = -B[2] / dt, Binv[3] = B[0] / dt;
    A[0] = Binv[0] * J[0] + Binv[1] * J[2];
    A[1] = Binv[0] * J[1] + Binv[1] * J[3];
    A[2] = Binv[2] * J[0] + Binv[3] * J[2];
    A[3] = Binv[2] * J[1] + Binv[3] * J[3];
    s00 = A[0] * A[0] + A[1] * A[1];
    s01 = A[0] * A[2] + A[1] * A[3];
    s11 = A[2] * A[2] + A[3] * A[3];
    gamma = sqrt(0.5 * (s00 + s11 + sqrt((s00 - s11) * (s00 - s11) + 4.0 * s01 * s01)));
    if (!(gamma > 1e-7))
        return 0;
    for (k = 0; k < 4; k++)
        r[k] = A[k] / gamma;
    /* the third row of the first two columns: unit columns, orthogonal to each other */
    b0 = 1.0 - r[0] * r[0] - r[2] * r[2];
    b1 = 1.0 - r[1] * r[1] - r[3] * r[3];
    b0 = b0 > 0.0 ? sqrt(b0) : 0.0;
    b1 = b1 > 0.0 ? sqrt(b1) : 0.0;
    if (-r[0] * r[1] - r[2] * r[3] < 0.0)
        b1 = -b1;
    for (s = 0; s < 2; s++) { /* the two solutions: the third row's sign (the mirror about the ray) */
        double sg = s ? -1.0 : 1.0, c1[3] = {r[0], r[2], sg * b0}, c2[3] = {r[1], r[3], sg * b1}, c3[3], Rt[9];
        c3[0] = c1[1] * c2[2] - c1[2] * c2[1];
        c3[1] = c1[2] * c2[0] - c1[0] * c2[2];
        c3[2] = c1[0] * c2[1] - c1[1] * c2[0];
        for (i = 0; i < 3; i++) {
            Rt[3 * i] = c1[i];
            Rt[3 * i + 1] = c2[i];
            Rt[3 * i + 2] = c3[i];
        }
        for (i = 0; i < 3; i++)
            for (k = 0; k < 3; k++)
                R[s][3 * i + k] = Rv[3 * i] * Rt[k] + Rv[3 * i + 1] * Rt[3 + k] + Rv[3 * i + 2] * Rt[6 + k];
    }
    {
        double e[2], t[2][3];
        for (s = 0; s < 2; s++) {
            double ss = 0.0;
            if (translation(R[s], (const double(*)[2])P, (const double(*)[2])x, t[s]) != 0)
                return 0;
            for (i = 0; i < 4; i++) { /* the error in the ideal image: it orders the two */
                double X = R[s][0] * P[i][0] + R[s][1] * P[i][1] + t[s][0];
                double Y = R[s][3] * P[i][0] + R[s][4] * P[i][1] + t[s][1];
                double Z = R[s][6] * P[i][0] + R[s][7] * P[i][1] + t[s][2];
                double du = X / Z - x[i][0], dv = Y / Z - x[i][1];
                ss += du * du + dv * dv;
            }
            e[s] = ss;
        }
        for (s = 0; s < 2; s++) {
            int o = (e[0] < e[1]) ? s : 1 - s;
            double px = 0.0, uv[2], X[3];
            ah_vis_rotvec(R[o], sol[s]);
            for (i = 0; i < 3; i++)
                sol[s][3 + i] = t[o][i];
            for (i = 0; i < 4; i++) { /* the pixel error with the lens, OpenCV's RMS over the 2N coordinates */
                X[0] = P[i][0], X[1] = P[i][1], X[2] = 0.0;
                if (ah_vis_project(c, R[o], NULL, t[o], X, uv, NULL) != 0) {
                    px = INFINITY;
                    break;
                }
                px += (uv[0] - corners[2 * i]) * (uv[0] - corners[2 * i]) +
                      (uv[1] - corners[2 * i + 1]) * (uv[1] - corners[2 * i + 1]);
            }
            sol[s][6] = sqrt(px / 8.0);
        }
    }
    return 2;
}
