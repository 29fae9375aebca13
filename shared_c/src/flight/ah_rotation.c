/* ah_rotation.c — quaternion and DH kinematics (see ah_rotation.h). */
#include "aerohook/ah_rotation.h"

#include <math.h>

#include "aerohook/ah_math.h"

/* eq 3.9a: [p0 q0 - p.q ; q0 p + p0 q + p x q] */
void ah_quat_mul(const double p[4], const double q[4], double out[4])
{
    double w = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3];
    double x = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2];
    double y = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1];
    double z = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0];
    out[0] = w; out[1] = x; out[2] = y; out[3] = z;
}

void ah_quat_conj(const double q[4], double out[4])
{
    out[0] = q[0]; out[1] = -q[1]; out[2] = -q[2]; out[3] = -q[3];
}

int ah_quat_normalize(double q[4])
{
    double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    double inv;
    if (!isfinite(n2)) return AH_ERR_NONFINITE;
    if (n2 < 1e-24) return AH_ERR_SINGULAR;
    inv = 1.0 / sqrt(n2);
    q[0] *= inv; q[1] *= inv; q[2] *= inv; q[3] *= inv;
    return AH_OK;
}

/* eq 3.14: v' = v + 2 q_v x (q_v x v + w v) */
void ah_quat_rotate(const double q[4], const double v[3], double out[3])
{
    double t[3], c[3], u[3];
    ah_v3_cross(q + 1, v, c);
    ah_v3_axpy(c, q[0], v, t);
    ah_v3_cross(q + 1, t, u);
    ah_v3_axpy(v, 2.0, u, out);
}

void ah_quat_rotate_inv(const double q[4], const double v[3], double out[3])
{
    double qc[4];
    ah_quat_conj(q, qc);
    ah_quat_rotate(qc, v, out);
}

/* eq 3.12, sign fixed: R = (w^2 - |v|^2) I + 2 w [v]x + 2 v v^T */
void ah_quat_to_mat(const double q[4], double r[9])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double s = w * w - (x * x + y * y + z * z);
    r[0] = s + 2.0 * x * x;       r[1] = 2.0 * (x * y - w * z); r[2] = 2.0 * (x * z + w * y);
    r[3] = 2.0 * (x * y + w * z); r[4] = s + 2.0 * y * y;       r[5] = 2.0 * (y * z - w * x);
    r[6] = 2.0 * (x * z - w * y); r[7] = 2.0 * (y * z + w * x); r[8] = s + 2.0 * z * z;
}

/* Shepperd: pick the largest of w^2, x^2, y^2, z^2 to divide by, so the result is
 * accurate for every rotation (the naive trace formula fails near 180 deg). */
void ah_quat_from_mat(const double r[9], double q[4])
{
    double tr = r[0] + r[4] + r[8];
    if (tr >= r[0] && tr >= r[4] && tr >= r[8]) {
        double s = 2.0 * sqrt(1.0 + tr);
        q[0] = 0.25 * s;
        q[1] = (r[7] - r[5]) / s;
        q[2] = (r[2] - r[6]) / s;
        q[3] = (r[3] - r[1]) / s;
    } else if (r[0] >= r[4] && r[0] >= r[8]) {
        double s = 2.0 * sqrt(1.0 + r[0] - r[4] - r[8]);
        q[0] = (r[7] - r[5]) / s;
        q[1] = 0.25 * s;
        q[2] = (r[1] + r[3]) / s;
        q[3] = (r[2] + r[6]) / s;
    } else if (r[4] >= r[8]) {
        double s = 2.0 * sqrt(1.0 + r[4] - r[0] - r[8]);
        q[0] = (r[2] - r[6]) / s;
        q[1] = (r[1] + r[3]) / s;
        q[2] = 0.25 * s;
        q[3] = (r[5] + r[7]) / s;
    } else {
        double s = 2.0 * sqrt(1.0 + r[8] - r[0] - r[4]);
        q[0] = (r[3] - r[1]) / s;
        q[1] = (r[2] + r[6]) / s;
        q[2] = (r[5] + r[7]) / s;
        q[3] = 0.25 * s;
    }
    if (q[0] < 0.0) { q[0] = -q[0]; q[1] = -q[1]; q[2] = -q[2]; q[3] = -q[3]; }
    (void)ah_quat_normalize(q);
}

/* eq 3.15: Xi(q) = [-q_v^T ; w I + [q_v]x] */
void ah_quat_xi(const double q[4], double xi[12])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    xi[0] = -x; xi[1] = -y; xi[2] = -z;
    xi[3] = w;  xi[4] = -z; xi[5] = y;
    xi[6] = z;  xi[7] = w;  xi[8] = -x;
    xi[9] = -y; xi[10] = x; xi[11] = w;
}

/* sin(x)/x with its Taylor series where the quotient loses precision. */
static double sinc(double x)
{
    double x2 = x * x;
    if (x2 < 1e-6) return 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
    return sin(x) / x;
}

/* Half-angle rotation quaternion of omega*dt: [cos(|w|dt/2), psi], eq 3.16c with
 * psi = sin(|w| dt/2)/|w| * w written as (dt/2) sinc(|w| dt/2) w. */
static void delta_quat(const double omega[3], double dt, double dq[4])
{
    double h = 0.5 * dt * ah_v3_norm(omega);
    double k = 0.5 * dt * sinc(h);
    dq[0] = cos(h);
    dq[1] = k * omega[0];
    dq[2] = k * omega[1];
    dq[3] = k * omega[2];
}

/* eq 3.16b: Omega = [c, -psi^T ; psi, c I - [psi]x] so that Omega q = q (x) dq. */
void ah_quat_omega(const double omega[3], double dt, double om[16])
{
    double d[4];
    delta_quat(omega, dt, d);
    om[0] = d[0];  om[1] = -d[1]; om[2] = -d[2]; om[3] = -d[3];
    om[4] = d[1];  om[5] = d[0];  om[6] = d[3];  om[7] = -d[2];
    om[8] = d[2];  om[9] = -d[3]; om[10] = d[0]; om[11] = d[1];
    om[12] = d[3]; om[13] = d[2]; om[14] = -d[1]; om[15] = d[0];
}

/* eq 3.16a in product form; the renormalization removes the rounding drift that
 * repeated products accumulate (it is a no-op to 1 ulp for a unit input). */
void ah_quat_propagate(const double q[4], const double omega[3], double dt, double out[4])
{
    double dq[4];
    delta_quat(omega, dt, dq);
    ah_quat_mul(q, dq, out);
    (void)ah_quat_normalize(out);
}

/* eq 5.5: q = [cos(|a|/2), sin(|a|/2)/|a| a] */
void ah_quat_from_rotvec(const double rv[3], double q[4])
{
    double h = 0.5 * ah_v3_norm(rv);
    double k = 0.5 * sinc(h);
    q[0] = cos(h);
    q[1] = k * rv[0];
    q[2] = k * rv[1];
    q[3] = k * rv[2];
}

/* angle = 2 atan2(|v|, w) is accurate everywhere (acos(w) is not near 0 and pi).
 * For small |v| the ratio angle/|v| -> 2/w is taken from its series. */
void ah_quat_to_rotvec(const double q[4], double rv[3])
{
    double w = q[0], s = 1.0, vn, ratio;
    if (w < 0.0) { w = -w; s = -1.0; }
    vn = ah_v3_norm(q + 1);
    if (vn < 1e-8) {
        /* 2 atan(vn/w)/vn = (2/w)(1 - vn^2/(3 w^2)) + O(vn^4) */
        ratio = (2.0 / w) * (1.0 - vn * vn / (3.0 * w * w));
    } else {
        ratio = 2.0 * atan2(vn, w) / vn;
    }
    rv[0] = s * ratio * q[1];
    rv[1] = s * ratio * q[2];
    rv[2] = s * ratio * q[3];
}

/* eq 5.21 */
int ah_grp_from_quat(const double dq[4], double a, double f, double dtheta[3])
{
    double den = a + dq[0];
    if (den == 0.0 || !isfinite(den)) return AH_ERR_SINGULAR;
    dtheta[0] = f * dq[1] / den;
    dtheta[1] = f * dq[2] / den;
    dtheta[2] = f * dq[3] / den;
    return AH_OK;
}

/* eq 5.22a-b */
int ah_quat_from_grp(const double dtheta[3], double a, double f, double dq[4])
{
    double n2 = ah_v3_dot(dtheta, dtheta);
    double f2 = f * f;
    double rad = f2 + (1.0 - a * a) * n2;
    double k;
    if (f == 0.0 || rad < 0.0 || !isfinite(n2)) return AH_ERR_ARG;
    dq[0] = (-a * n2 + f * sqrt(rad)) / (f2 + n2);
    k = (a + dq[0]) / f;
    dq[1] = k * dtheta[0];
    dq[2] = k * dtheta[1];
    dq[3] = k * dtheta[2];
    return AH_OK;
}

/* eq 3.31, modified (Craig) DH */
void ah_dh_transform(const ah_dh_row_t *row, double theta, double t[16])
{
    double th = theta + row->theta_offset;
    double ct = cos(th), st = sin(th), ca = cos(row->alpha), sa = sin(row->alpha);
    t[0] = ct;      t[1] = -st;     t[2] = 0.0;  t[3] = row->a;
    t[4] = st * ca; t[5] = ct * ca; t[6] = -sa;  t[7] = -row->d * sa;
    t[8] = st * sa; t[9] = ct * sa; t[10] = ca;  t[11] = row->d * ca;
    t[12] = 0.0;    t[13] = 0.0;    t[14] = 0.0; t[15] = 1.0;
}

void ah_tf_mul(const double a[16], const double b[16], double c[16])
{
    int i, j;
    for (i = 0; i < 4; ++i)
        for (j = 0; j < 4; ++j)
            c[i * 4 + j] = a[i * 4] * b[j] + a[i * 4 + 1] * b[4 + j] + a[i * 4 + 2] * b[8 + j] +
                           a[i * 4 + 3] * b[12 + j];
}

/* eq 3.32: ^0T_i = prod_{j=1..i} ^{j-1}T_j, right-multiplied */
int ah_dh_chain(const ah_dh_row_t *rows, const double *theta, int n, double *t_out)
{
    double step[16];
    int i;
    if (!rows || !theta || !t_out || n < 1 || n > 8) return AH_ERR_ARG;
    ah_dh_transform(&rows[0], theta[0], t_out);
    for (i = 1; i < n; ++i) {
        ah_dh_transform(&rows[i], theta[i], step);
        ah_tf_mul(t_out + 16 * (i - 1), step, t_out + 16 * i);
    }
    return AH_OK;
}
