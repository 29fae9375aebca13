/* ah_dyn_lane.h — internal (not a public header): the building blocks of the
 * straight-line dynamics kernels of ah_aba.c, ah_rnea.c, ah_crba.c and
 * ah_dyn_batch.c, specialised to this model's topology: a floating base {B} and
 * two revolute joints, each turning about z of its child frame, placed by a
 * modified-DH row (fixed part R_fix, p_fix of ah_dyn_model_t, then Rot_z(theta)).
 *
 * Everything here is static inline, loop-free after unrolling and branch-free, so
 * one kernel serves both entry points: a single call inlines it as scalar code, and
 * the batch loops of the same files inline it into a loop over states that the
 * compiler vectorises across states (one state per SIMD lane). The model's numbers
 * (masses, inertias, DH rows, gravity) are runtime inputs read from the model.
 *
 * Spatial conventions are those of ah_spatial.h (linear first; pose (R, p) = child
 * axes and origin in the parent; S = e_6). Dependencies: after editing this header
 * alone, touch the .c files that include it (setuptools rebuilds changed .c only). */
#ifndef AH_DYN_LANE_H
#define AH_DYN_LANE_H

#include <math.h>
#include <string.h>

#include "aerohook/ah_dynamics.h"

/* The kernels must inline whole into the batch loops: a call left in a loop body
 * stops its vectorisation, and so does a loop left in it: AH_UNROLL unrolls the
 * small fixed-count loops completely. */
#if defined(__GNUC__)
#define AH_LANE_FN static inline __attribute__((always_inline))
#define AH_UNROLL _Pragma("GCC unroll 64")
#else
#define AH_LANE_FN static inline
#define AH_UNROLL
#endif

/* |theta| up to which the lane sine/cosine below is used; beyond it (and for NaN),
 * a batch row is recomputed by the single call (libm) */
#define AH_LANE_TRIG_MAX 1.0e5
/* ah_quat_normalize's threshold on |q|^2 (a smaller quaternion is singular) */
#define AH_LANE_Q2_MIN 1e-24

/* sin and cos of x for |x| <= AH_LANE_TRIG_MAX, branch-free so that it vectorises:
 * Cody-Waite reduction r = x - k pi/2 with pi/2 split in three parts (the first two
 * have 33 significant bits, so k P1 and k P2 are exact for |k| < 2^20), then the
 * Taylor series of sin and cos on |r| <= pi/4 up to r^15 and r^16 (the next terms,
 * r^17/17! and r^18/18!, are below 1e-16 there), and the quadrant q = k mod 4. Within
 * an ulp or two of libm's. The quadrant stays in doubles (exact: k is a small integer),
 * so that the selects vectorise as compares and blends instead of moving every
 * lane through an integer register: floor(k / 4) = round((k - 1.5) / 4), never a tie.
 *
 * The reduction and the two polynomials are a macro on values of type T (double here,
 * a vector of doubles in ah_dyn_vec.h), so that the single calls and the batch's
 * vector kernels share their expressions, and so their rounding, whatever the type:
 * ps = sin r, pc = cos r, q = the quadrant. Only the selects are written per type. */
#define AH_LANE_SINCOS_POLY(T, x, ps, pc, q)                                                                 \
    do {                                                                                                    \
        const double magic_ = 6755399441055744.0; /* 1.5 * 2^52: adding it rounds to an integer */          \
        const double p1_ = 1.5707963267341256, p2_ = 6.077100506303966e-11, p3_ = 2.0222662487959506e-21;  \
        T k_ = ((x) * 0.6366197723675814 + magic_) - magic_, r_, r2_;                                       \
        r_ = (((x) - k_ * p1_) - k_ * p2_) - k_ * p3_;                                                      \
        r2_ = r_ * r_;                                                                                      \
        (ps) = r_ + r_ * r2_ * (-1.0 / 6 + r2_ * (1.0 / 120 + r2_ * (-1.0 / 5040 + r2_ * (1.0 / 362880 +      \
               r2_ * (-1.0 / 39916800 + r2_ * (1.0 / 6227020800.0 + r2_ * (-1.0 / 1307674368000.0)))))));     \
        (pc) = 1.0 + r2_ * (-0.5 + r2_ * (1.0 / 24 + r2_ * (-1.0 / 720 + r2_ * (1.0 / 40320 +                \
               r2_ * (-1.0 / 3628800 + r2_ * (1.0 / 479001600 + r2_ * (-1.0 / 87178291200.0 +                \
               r2_ * (1.0 / 20922789888000.0))))))));                                                        \
        (q) = k_ - 4.0 * (((k_ - 1.5) * 0.25 + magic_) - magic_); /* 0, 1, 2 or 3 */                       \
    } while (0)

AH_LANE_FN void ah_lane_sincos(double x, double *c_out, double *s_out)
{
    double ps, pc, q, s, c;
    AH_LANE_SINCOS_POLY(double, x, ps, pc, q);
    s = (q == 1.0 || q == 3.0) ? pc : ps;
    c = (q == 1.0 || q == 3.0) ? ps : pc;
    *s_out = q >= 2.0 ? -s : s;
    *c_out = (q == 1.0 || q == 2.0) ? -c : c;
}

AH_LANE_FN void ah_lane_cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

AH_LANE_FN void ah_lane_mulv(const double R[9], const double v[3], double o[3])
{
    o[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    o[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    o[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

AH_LANE_FN void ah_lane_tmulv(const double R[9], const double v[3], double o[3])
{
    o[0] = R[0] * v[0] + R[3] * v[1] + R[6] * v[2];
    o[1] = R[1] * v[0] + R[4] * v[1] + R[7] * v[2];
    o[2] = R[2] * v[0] + R[5] * v[1] + R[8] * v[2];
}

/* o = R_fix Rot_z(theta) for c = cos theta, s = sin theta: columns 0 and 1 turn, column 2 stays */
AH_LANE_FN void ah_lane_joint_rot(const double F[9], double c, double s, double o[9])
{
    o[0] = c * F[0] + s * F[1];
    o[1] = -s * F[0] + c * F[1];
    o[2] = F[2];
    o[3] = c * F[3] + s * F[4];
    o[4] = -s * F[3] + c * F[4];
    o[5] = F[5];
    o[6] = c * F[6] + s * F[7];
    o[7] = -s * F[6] + c * F[7];
    o[8] = F[8];
}

/* R = Q(q) / |q|^2 of eq 3.13 from q = (w, x, y, z), sq = w^2 - |(x, y, z)|^2 and inv = 1 / |q|^2:
 * a macro, so that the scalar kernels and the vector ones of ah_dyn_vec.h share its
 * expressions (and so their rounding) whatever the type */
#define AH_LANE_QUAT_R(R, w, x, y, z, sq, inv)         \
    do {                                               \
        (R)[0] = ((sq) + 2.0 * (x) * (x)) * (inv);     \
        (R)[1] = 2.0 * ((x) * (y) - (w) * (z)) * (inv); \
        (R)[2] = 2.0 * ((x) * (z) + (w) * (y)) * (inv); \
        (R)[3] = 2.0 * ((x) * (y) + (w) * (z)) * (inv); \
        (R)[4] = ((sq) + 2.0 * (y) * (y)) * (inv);     \
        (R)[5] = 2.0 * ((y) * (z) - (w) * (x)) * (inv); \
        (R)[6] = 2.0 * ((x) * (z) - (w) * (y)) * (inv); \
        (R)[7] = 2.0 * ((y) * (z) + (w) * (x)) * (inv); \
        (R)[8] = ((sq) + 2.0 * (z) * (z)) * (inv);     \
    } while (0)

/* Per-state poses: the base rotation R(q) for the (not necessarily unit) q of xi,
 * R = Q(q) / |q|^2 with Q the quadratic form of eq 3.13 (no square root), and the
 * joint rotations R_fix Rot_z(theta_k) from c = cos theta_k, s = sin theta_k.
 * Returns |q|^2. */
AH_LANE_FN double ah_lane_pose(const ah_dyn_model_t *m, const double xi[9], const double c[2], const double s[2],
                                  double R[9], double Rj[18])
{
    double w = xi[3], x = xi[4], y = xi[5], z = xi[6];
    double n2 = w * w + x * x + y * y + z * z, inv = 1.0 / n2, sq = w * w - (x * x + y * y + z * z);
    AH_LANE_QUAT_R(R, w, x, y, z, sq, inv);
    ah_lane_joint_rot(m->joint_R, c[0], s[0], Rj);
    ah_lane_joint_rot(m->joint_R + 9, c[1], s[1], Rj + 9);
    return n2;
}

/* mc = X mp: a motion from the parent to the child frame (RBDA ch. 2):
 * omega_c = R^T omega, v_c = R^T (v + omega x p) */
AH_LANE_FN void ah_lane_motion_in(const double R[9], const double p[3], const double mp[6], double mc[6])
{
    double t[3];
    ah_lane_cross(mp + 3, p, t);
    t[0] += mp[0];
    t[1] += mp[1];
    t[2] += mp[2];
    ah_lane_tmulv(R, t, mc);
    ah_lane_tmulv(R, mp + 3, mc + 3);
}

/* fp = X^T fc: a force from the child to the parent frame: f = R f_c, n = R n_c + p x f */
AH_LANE_FN void ah_lane_force_out(const double R[9], const double p[3], const double fc[6], double fp[6])
{
    double pf[3];
    ah_lane_mulv(R, fc, fp);
    ah_lane_mulv(R, fc + 3, fp + 3);
    ah_lane_cross(p, fp, pf);
    fp[3] += pf[0];
    fp[4] += pf[1];
    fp[5] += pf[2];
}

/* f = I v for a rigid inertia (mass ms, first moment h = m c, rotational inertia Io
 * about the frame origin; RBDA ch. 2): f = m v - h x omega, n = Io omega + h x v */
AH_LANE_FN void ah_lane_rigid_apply(double ms, const double h[3], const double Io[9], const double v[6],
                                       double f[6])
{
    double hw[3], hv[3];
    ah_lane_cross(h, v + 3, hw);
    ah_lane_cross(h, v, hv);
    f[0] = ms * v[0] - hw[0];
    f[1] = ms * v[1] - hw[1];
    f[2] = ms * v[2] - hw[2];
    f[3] = Io[0] * v[3] + Io[1] * v[4] + Io[2] * v[5] + hv[0];
    f[4] = Io[3] * v[3] + Io[4] * v[4] + Io[5] * v[5] + hv[1];
    f[5] = Io[6] * v[3] + Io[7] * v[4] + Io[8] * v[5] + hv[2];
}

/* o = v x* f, the spatial force cross product (RBDA ch. 2): [omega x f; omega x n + v x f] */
AH_LANE_FN void ah_lane_cross_force(const double v[6], const double f[6], double o[6])
{
    double a[3], b[3];
    ah_lane_cross(v + 3, f, o);
    ah_lane_cross(v + 3, f + 3, a);
    ah_lane_cross(v, f, b);
    o[3] = a[0] + b[0];
    o[4] = a[1] + b[1];
    o[5] = a[2] + b[2];
}

/* The rigid inertia (m, h, I) of a child carried to its parent and added to (mp, hp, Ip)
 * (X^T I X of RBDA ch. 2 for a rigid body, kept as 10 numbers):
 * h' = R h, I' = R I R^T + 2 (h'.p) 1 - (h' p^T + p h'^T) + m (|p|^2 1 - p p^T), hp += h' + m p. */
AH_LANE_FN void ah_lane_rigid_out(const double R[9], const double p[3], double m, const double h[3],
                                     const double I[9], double *mp, double hp[3], double Ip[9])
{
    double t[9], hr[3], hd, p2;
    int i, j;
    AH_UNROLL
    for (i = 0; i < 3; ++i)
        AH_UNROLL
        for (j = 0; j < 3; ++j) t[3 * i + j] = R[3 * i] * I[j] + R[3 * i + 1] * I[3 + j] + R[3 * i + 2] * I[6 + j];
    ah_lane_mulv(R, h, hr);
    hd = hr[0] * p[0] + hr[1] * p[1] + hr[2] * p[2];
    p2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    AH_UNROLL
    for (i = 0; i < 3; ++i)
        AH_UNROLL
        for (j = i; j < 3; ++j) {
            double v = t[3 * i] * R[3 * j] + t[3 * i + 1] * R[3 * j + 1] + t[3 * i + 2] * R[3 * j + 2];
            v += (i == j ? 2.0 * hd + m * p2 : 0.0) - (hr[i] * p[j] + p[i] * hr[j]) - m * p[i] * p[j];
            Ip[3 * i + j] += v;
            if (j != i) Ip[3 * j + i] += v;
        }
    AH_UNROLL
    for (i = 0; i < 3; ++i) hp[i] += hr[i] + m * p[i];
    *mp += m;
}

#endif /* AH_DYN_LANE_H */
