/* ah_vis_camera: OpenCV's camera model (projectPoints, undistortPoints, Rodrigues) with the
 * derivatives the pose refinement and the covariance need. */
#include "ah_vis.h"

#include <math.h>

void ah_vis_distort(const ah_vis_cam_t *c, double x, double y, double *xd, double *yd, double *J)
{
    const double *k = c->k;
    double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    double num = 1.0 + k[0] * r2 + k[1] * r4 + k[4] * r6;
    double iden = 1.0 / (1.0 + k[5] * r2 + k[6] * r4 + k[7] * r6);
    double rad = num * iden;
    *xd = x * rad + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x) + k[8] * r2 + k[9] * r4;
    *yd = y * rad + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y + k[10] * r2 + k[11] * r4;
    if (J) {
        /* d rad / d r2, then d r2 = 2 x dx + 2 y dy */
        double drad = (k[0] + 2.0 * k[1] * r2 + 3.0 * k[4] * r4) * iden -
                      num * iden * iden * (k[5] + 2.0 * k[6] * r2 + 3.0 * k[7] * r4);
        double sx = k[8] + 2.0 * k[9] * r2, sy = k[10] + 2.0 * k[11] * r2;
        J[0] = rad + 2.0 * x * x * drad + 2.0 * k[2] * y + 6.0 * k[3] * x + 2.0 * x * sx;
        J[1] = 2.0 * x * y * drad + 2.0 * k[2] * x + 2.0 * k[3] * y + 2.0 * y * sx;
        J[2] = 2.0 * x * y * drad + 2.0 * k[2] * x + 2.0 * k[3] * y + 2.0 * x * sy;
        J[3] = rad + 2.0 * y * y * drad + 6.0 * k[2] * y + 2.0 * k[3] * x + 2.0 * y * sy;
    }
}

void ah_vis_undistort(const ah_vis_cam_t *c, double u, double v, double *xo, double *yo)
{
    const double *k = c->k;
    double x0 = (u - c->cx) / c->fx, y0 = (v - c->cy) / c->fy, x = x0, y = y0;
    int it;
    for (it = 0; it < 5; it++) {
        double r2 = x * x + y * y;
        double icdist = (1.0 + ((k[7] * r2 + k[6]) * r2 + k[5]) * r2) / (1.0 + ((k[4] * r2 + k[1]) * r2 + k[0]) * r2);
        double dx, dy;
        if (icdist < 0.0) { /* the model folds over here: OpenCV gives the point back as it is */
            x = x0;
            y = y0;
            break;
        }
        dx = 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x) + k[8] * r2 + k[9] * r2 * r2;
        dy = k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y + k[10] * r2 + k[11] * r2 * r2;
        x = (x0 - dx) * icdist;
        y = (y0 - dy) * icdist;
    }
    *xo = x;
    *yo = y;
}

static void skew(const double a[3], double S[9])
{
    S[0] = 0.0;   S[1] = -a[2]; S[2] = a[1];
    S[3] = a[2];  S[4] = 0.0;   S[5] = -a[0];
    S[6] = -a[1]; S[7] = a[0];  S[8] = 0.0;
}

void ah_vis_rodrigues(const double r[3], double R[9], double *dR)
{
    double th2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2], th = sqrt(th2);
    int i, j, l;
    if (th < 1e-7) { /* R = I + [r]x to first order; dR/dr_k = [e_k]x */
        double S[9];
        skew(r, S);
        for (i = 0; i < 9; i++)
            R[i] = S[i] + (i % 4 == 0 ? 1.0 : 0.0);
        if (dR) {
            for (l = 0; l < 3; l++) {
                double e[3] = {0.0, 0.0, 0.0};
                e[l] = 1.0;
                skew(e, dR + 9 * l);
            }
        }
        return;
    }
    {
        double kx = r[0] / th, ky = r[1] / th, kz = r[2] / th, c = cos(th), s = sin(th), c1 = 1.0 - c;
        R[0] = c + c1 * kx * kx;      R[1] = c1 * kx * ky - s * kz; R[2] = c1 * kx * kz + s * ky;
        R[3] = c1 * kx * ky + s * kz; R[4] = c + c1 * ky * ky;      R[5] = c1 * ky * kz - s * kx;
        R[6] = c1 * kx * kz - s * ky; R[7] = c1 * ky * kz + s * kx; R[8] = c + c1 * kz * kz;
    }
    if (!dR)
        return;
    /* Gallego & Yezzi, "A compact formula for the derivative of a 3-D rotation in exponential
     * coordinates" (2015): dR/dr_l = (r_l [r]x + [r x ((I - R) e_l)]x) R / |r|^2 */
    for (l = 0; l < 3; l++) {
        double w[3] = {-R[l], -R[3 + l], -R[6 + l]}, v[3], A[9], S[9];
        w[l] += 1.0;
        v[0] = r[1] * w[2] - r[2] * w[1];
        v[1] = r[2] * w[0] - r[0] * w[2];
        v[2] = r[0] * w[1] - r[1] * w[0];
        skew(r, A);
        skew(v, S);
        for (i = 0; i < 9; i++)
            A[i] = (r[l] * A[i] + S[i]) / th2;
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++)
                dR[9 * l + 3 * i + j] = A[3 * i] * R[j] + A[3 * i + 1] * R[3 + j] + A[3 * i + 2] * R[6 + j];
    }
}

void ah_vis_rotvec(const double R[9], double r[3])
{
    /* the unit quaternion (Shepperd's choice of the largest component), then its axis-angle */
    double tr = R[0] + R[4] + R[8], q[4], n, vn, th;
    if (tr > R[0] && tr > R[4] && tr > R[8]) {
        q[0] = 1.0 + tr;
        q[1] = R[7] - R[5];
        q[2] = R[2] - R[6];
        q[3] = R[3] - R[1];
    } else if (R[0] >= R[4] && R[0] >= R[8]) {
        q[0] = R[7] - R[5];
        q[1] = 1.0 + R[0] - R[4] - R[8];
        q[2] = R[1] + R[3];
        q[3] = R[2] + R[6];
    } else if (R[4] >= R[8]) {
        q[0] = R[2] - R[6];
        q[1] = R[1] + R[3];
        q[2] = 1.0 + R[4] - R[0] - R[8];
        q[3] = R[5] + R[7];
    } else {
        q[0] = R[3] - R[1];
        q[1] = R[2] + R[6];
        q[2] = R[5] + R[7];
        q[3] = 1.0 + R[8] - R[0] - R[4];
    }
    if (q[0] < 0.0) {
        q[0] = -q[0]; q[1] = -q[1]; q[2] = -q[2]; q[3] = -q[3];
    }
    n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    vn = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (vn < 1e-300) {
        r[0] = r[1] = r[2] = 0.0;
        return;
    }
    th = 2.0 * atan2(vn / n, q[0] / n);
    r[0] = q[1] / vn * th;
    r[1] = q[2] / vn * th;
    r[2] = q[3] / vn * th;
}

double ah_vis_rotation_angle(const double Ra[9], const double Rb[9])
{
    double s = 0.0, cth;
    int i;
    for (i = 0; i < 9; i++) /* trace(Ra^T Rb) */
        s += Ra[i] * Rb[i];
    cth = 0.5 * (s - 1.0);
    return acos(cth > 1.0 ? 1.0 : (cth < -1.0 ? -1.0 : cth));
}

int ah_vis_project(const ah_vis_cam_t *c, const double R[9], const double *dR, const double t[3],
                   const double X[3], double uv[2], double *J)
{
    double Xc[3], x, y, xd, yd, D[4], iz;
    int i, l;
    for (i = 0; i < 3; i++)
        Xc[i] = R[3 * i] * X[0] + R[3 * i + 1] * X[1] + R[3 * i + 2] * X[2] + t[i];
    if (!(Xc[2] > 0.0))
        return -1;
    iz = 1.0 / Xc[2];
    x = Xc[0] * iz;
    y = Xc[1] * iz;
    ah_vis_distort(c, x, y, &xd, &yd, J ? D : NULL);
    uv[0] = c->fx * xd + c->cx;
    uv[1] = c->fy * yd + c->cy;
    if (J) {
        /* d(u, v)/dXc = diag(fx, fy) D d(x, y)/dXc, d(x, y)/dXc = [[1/z, 0, -x/z], [0, 1/z, -y/z]] */
        double P[2][3];
        for (i = 0; i < 2; i++) {
            double f = i == 0 ? c->fx : c->fy, a = D[2 * i], b = D[2 * i + 1];
            P[i][0] = f * a * iz;
            P[i][1] = f * b * iz;
            P[i][2] = -f * (a * x + b * y) * iz;
        }
        for (l = 0; l < 3; l++) {
            const double *Dl = dR + 9 * l;
            double g[3]; /* dXc/dr_l = dR/dr_l X */
            for (i = 0; i < 3; i++)
                g[i] = Dl[3 * i] * X[0] + Dl[3 * i + 1] * X[1] + Dl[3 * i + 2] * X[2];
            for (i = 0; i < 2; i++) {
                J[6 * i + l] = P[i][0] * g[0] + P[i][1] * g[1] + P[i][2] * g[2];
                J[6 * i + 3 + l] = P[i][l];
            }
        }
    }
    return 0;
}
