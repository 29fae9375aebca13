/* ah_lagrange_dual.h — forward-mode dual numbers for ah_lagrange.c (private to it,
 * not a public header): exact first derivatives of M(xi) without finite differences.
 * Everything is static inline and allocation-free; values are passed by value. */
#ifndef AH_LAGRANGE_DUAL_H
#define AH_LAGRANGE_DUAL_H

#include "aerohook/ah_lagrange.h"

/* ------------------------------------------------------------------ dual numbers */
/* Three forward-mode types, so that no work is spent on derivatives known to be zero:
 *   lg_dual_t  value + derivatives along xi[3 + k], k < LG_ND (q0..q3, theta1, theta2)
 *   lg_dq_t    value + derivatives along q0..q3 only: R(q), Xi(q), Psi(q), q^T q
 *   lg_dt_t    value + derivatives along theta1, theta2 only: the arm's kinematics
 *              in {L0}, which do not depend on q
 * The mixed products (dfma_qt, dmul_qf, dfma_qf) return full lg_dual_t values. */
#define LG_ND 6
#define LG_NT 2
typedef char lg_nd_fits[(LG_ND <= AH_LG_DUAL_MAX) ? 1 : -1];

typedef struct {
    double v;
    double d[LG_ND];
} lg_dual_t;

typedef struct {
    double v;
    double d[LG_NT];
} lg_dt_t;

static inline lg_dual_t dc(double c)
{
    lg_dual_t r;
    int k;
    r.v = c;
    for (k = 0; k < LG_ND; ++k) r.d[k] = 0.0;
    return r;
}

/* a theta-only dual as a full one */
static inline lg_dual_t dlift(lg_dt_t a)
{
    lg_dual_t r = dc(a.v);
    r.d[4] = a.d[0];
    r.d[5] = a.d[1];
    return r;
}

static inline lg_dual_t dadd(lg_dual_t a, lg_dual_t b)
{
    int k;
    a.v += b.v;
    for (k = 0; k < LG_ND; ++k) a.d[k] += b.d[k];
    return a;
}

static inline lg_dual_t dscale(lg_dual_t a, double s)
{
    int k;
    a.v *= s;
    for (k = 0; k < LG_ND; ++k) a.d[k] *= s;
    return a;
}

/* ---- q-only duals (derivatives along q0..q3) and the mixed products ---- */
typedef struct {
    double v;
    double d[4];
} lg_dq_t;

static inline lg_dq_t qvar(double x, int dir)
{
    lg_dq_t r;
    int k;
    r.v = x;
    for (k = 0; k < 4; ++k) r.d[k] = (k == dir) ? 1.0 : 0.0;
    return r;
}

static inline lg_dq_t qadd(lg_dq_t a, lg_dq_t b)
{
    int k;
    a.v += b.v;
    for (k = 0; k < 4; ++k) a.d[k] += b.d[k];
    return a;
}

static inline lg_dq_t qsub(lg_dq_t a, lg_dq_t b)
{
    int k;
    a.v -= b.v;
    for (k = 0; k < 4; ++k) a.d[k] -= b.d[k];
    return a;
}

static inline lg_dq_t qscale(lg_dq_t a, double s)
{
    int k;
    a.v *= s;
    for (k = 0; k < 4; ++k) a.d[k] *= s;
    return a;
}

static inline lg_dq_t qmul(lg_dq_t a, lg_dq_t b)
{
    lg_dq_t r;
    int k;
    r.v = a.v * b.v;
    for (k = 0; k < 4; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k];
    return r;
}

static inline lg_dual_t dlift_q(lg_dq_t a)
{
    lg_dual_t r;
    int k;
    r.v = a.v;
    for (k = 0; k < 4; ++k) r.d[k] = a.d[k];
    r.d[4] = 0.0;
    r.d[5] = 0.0;
    return r;
}

/* *acc += a b for a q-only a and a theta-only b */
static inline void dfma_qt(lg_dual_t *acc, lg_dq_t a, lg_dt_t b)
{
    int k;
    acc->v += a.v * b.v;
    for (k = 0; k < 4; ++k) acc->d[k] += a.d[k] * b.v;
    acc->d[4] += a.v * b.d[0];
    acc->d[5] += a.v * b.d[1];
}

/* a b for a q-only a and a full b */
static inline lg_dual_t dmul_qf(lg_dq_t a, lg_dual_t b)
{
    lg_dual_t r;
    int k;
    r.v = a.v * b.v;
    for (k = 0; k < 4; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k];
    r.d[4] = a.v * b.d[4];
    r.d[5] = a.v * b.d[5];
    return r;
}

/* *acc += a b for a q-only a and a full b */
static inline void dfma_qf(lg_dual_t *acc, lg_dq_t a, lg_dual_t b)
{
    int k;
    acc->v += a.v * b.v;
    for (k = 0; k < 4; ++k) acc->d[k] += a.d[k] * b.v + a.v * b.d[k];
    acc->d[4] += a.v * b.d[4];
    acc->d[5] += a.v * b.d[5];
}

/* ---- theta-only duals ---- */
static inline lg_dt_t tc(double c)
{
    lg_dt_t r;
    r.v = c;
    r.d[0] = 0.0;
    r.d[1] = 0.0;
    return r;
}

static inline lg_dt_t tadd(lg_dt_t a, lg_dt_t b)
{
    a.v += b.v;
    a.d[0] += b.d[0];
    a.d[1] += b.d[1];
    return a;
}

static inline lg_dt_t tsub(lg_dt_t a, lg_dt_t b)
{
    a.v -= b.v;
    a.d[0] -= b.d[0];
    a.d[1] -= b.d[1];
    return a;
}

static inline lg_dt_t tscale(lg_dt_t a, double s)
{
    a.v *= s;
    a.d[0] *= s;
    a.d[1] *= s;
    return a;
}

static inline lg_dt_t tmul(lg_dt_t a, lg_dt_t b)
{
    lg_dt_t r;
    r.v = a.v * b.v;
    r.d[0] = a.d[0] * b.v + a.v * b.d[0];
    r.d[1] = a.d[1] * b.v + a.v * b.d[1];
    return r;
}

/* *acc += a b */
static inline void tfma(lg_dt_t *acc, lg_dt_t a, lg_dt_t b)
{
    acc->v += a.v * b.v;
    acc->d[0] += a.d[0] * b.v + a.v * b.d[0];
    acc->d[1] += a.d[1] * b.v + a.v * b.d[1];
}

/* *acc += s a (s a plain number) */
static inline void taxpy(lg_dt_t *acc, double s, lg_dt_t a)
{
    acc->v += s * a.v;
    acc->d[0] += s * a.d[0];
    acc->d[1] += s * a.d[1];
}

static inline void t3_cross(const lg_dt_t a[3], const lg_dt_t b[3], lg_dt_t out[3])
{
    out[0] = tsub(tmul(a[1], b[2]), tmul(a[2], b[1]));
    out[1] = tsub(tmul(a[2], b[0]), tmul(a[0], b[2]));
    out[2] = tsub(tmul(a[0], b[1]), tmul(a[1], b[0]));
}

static inline void t3_mul(const lg_dt_t a[9], const lg_dt_t b[9], lg_dt_t out[9])
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            lg_dt_t s = tmul(a[3 * i], b[j]);
            tfma(&s, a[3 * i + 1], b[3 + j]);
            tfma(&s, a[3 * i + 2], b[6 + j]);
            out[3 * i + j] = s;
        }
}

/* out = A x for a constant x */
static inline void t3_mulv_c(const lg_dt_t a[9], const double x[3], lg_dt_t out[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        lg_dt_t s = tscale(a[3 * i], x[0]);
        taxpy(&s, x[1], a[3 * i + 1]);
        taxpy(&s, x[2], a[3 * i + 2]);
        out[i] = s;
    }
}

/* out = A Phi A^T for a constant symmetric Phi (eq 3.56, here into {L0}) */
static inline void t3_congruence(const lg_dt_t a[9], const double phi[9], lg_dt_t out[9])
{
    lg_dt_t ap[9];
    int i, j, k;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            lg_dt_t s = tc(0.0);
            for (k = 0; k < 3; ++k) taxpy(&s, phi[3 * k + j], a[3 * i + k]);
            ap[3 * i + j] = s;
        }
    for (i = 0; i < 3; ++i)
        for (j = i; j < 3; ++j) {
            lg_dt_t s = tmul(ap[3 * i], a[3 * j]);
            tfma(&s, ap[3 * i + 1], a[3 * j + 1]);
            tfma(&s, ap[3 * i + 2], a[3 * j + 2]);
            out[3 * i + j] = s;
            out[3 * j + i] = s;
        }
}

#endif /* AH_LAGRANGE_DUAL_H */
