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
 * The spatial algebra (and, in ah_dyn_kernels.h, the ABA) is written once for any
 * element type in ah_dyn_lane_t.h (ah_dyn_aba_t.h) and instantiated here for double;
 * ah_dyn_vec_aba.h instantiates the same source on GCC vectors of four states.
 *
 * Spatial conventions are those of ah_spatial.h (linear first; pose (R, p) = child
 * axes and origin in the parent; S = e_6). Dependencies: after editing this header
 * (or one it includes) alone, touch the .c files that include it (setuptools rebuilds
 * changed .c only). */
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

/* the spatial algebra (ah_lane_cross, _mulv, _tmulv, _motion_in, _force_out,
 * _rigid_apply, _cross_force, _rigid_out) for double, from ah_dyn_lane_t.h; the element-type
 * macros stay defined for the ABA of ah_dyn_kernels.h */
#define AH_LT_T double
#define AH_LT_FN(f) ah_lane_##f
#define AH_LT_C(x) (x)
#define AH_LT_MIN(a, b) ((a) < (b) ? (a) : (b))
#define AH_LT_M ah_dyn_model_t
#include "ah_dyn_lane_t.h"

#endif /* AH_DYN_LANE_H */
