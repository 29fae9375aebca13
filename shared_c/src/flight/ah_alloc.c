/* ah_alloc.c — rotor allocation with prioritized saturation (see ah_alloc.h). */
#include "aerohook/ah_alloc.h"
#include "aerohook/ah_control_defaults.h"

#include <math.h>

#include "aerohook/ah_math.h"

/* Gauss-Jordan inverse of a 4x4 with partial pivoting. */
static int inv4(const double *m, double *out)
{
    double a[4][8];
    int i, j, k;
    for (i = 0; i < 4; ++i)
        for (j = 0; j < 8; ++j) a[i][j] = (j < 4) ? m[i * 4 + j] : (j - 4 == i ? 1.0 : 0.0);
    for (k = 0; k < 4; ++k) {
        int piv = k;
        double best = fabs(a[k][k]);
        for (i = k + 1; i < 4; ++i)
            if (fabs(a[i][k]) > best) { best = fabs(a[i][k]); piv = i; }
        if (!(best > 1e-12)) return AH_ERR_SINGULAR;
        if (piv != k)
            for (j = 0; j < 8; ++j) { double t = a[k][j]; a[k][j] = a[piv][j]; a[piv][j] = t; }
        for (j = k + 1; j < 8; ++j) a[k][j] /= a[k][k];
        a[k][k] = 1.0;
        for (i = 0; i < 4; ++i) {
            double f = a[i][k];
            if (i == k || f == 0.0) continue;
            for (j = k; j < 8; ++j) a[i][j] -= f * a[k][j];
        }
    }
    for (i = 0; i < 4; ++i)
        for (j = 0; j < 4; ++j) out[i * 4 + j] = a[i][4 + j];
    return AH_OK;
}

int ah_alloc_init(ah_alloc_t *al, const ah_vehicle_t *p)
{
    int i;
    double kappa, w_max;
    if (!al || !p) return AH_ERR_ARG;
    if (ah_vehicle_check(p) != AH_OK) return AH_ERR_RANGE;
    kappa = p->k_tau / p->k_t;
    for (i = 0; i < AH_NUM_ROTORS; ++i) {
        const double *s = p->rotor_pos + 3 * i;
        al->a[0 * 4 + i] = 1.0;                     /* eq 3.23: thrust along +z_B */
        al->a[1 * 4 + i] = s[1];                    /* s_i x f_i z_B, x component */
        al->a[2 * 4 + i] = -s[0];                   /* y component */
        al->a[3 * 4 + i] = -p->rotor_spin[i] * kappa; /* drag torque, sign of docs/conventions.md */
    }
    w_max = p->k_r * 100.0;
    al->f_max = p->k_t * w_max * w_max;
    al->k_t = p->k_t;
    al->k_r = p->k_r;
    al->battery_nominal = p->battery_nominal;
    al->u_min = AH_ALLOC_U_MIN; /* ESC_THR_MIN / ESC_THR_MAX of params.toml */
    al->u_max = AH_ALLOC_U_MAX;
    return inv4(al->a, al->a_inv);
}

static void apply_inv(const ah_alloc_t *al, const double w[4], double f[4])
{
    int i;
    for (i = 0; i < 4; ++i)
        f[i] = al->a_inv[i * 4] * w[0] + al->a_inv[i * 4 + 1] * w[1] + al->a_inv[i * 4 + 2] * w[2] +
               al->a_inv[i * 4 + 3] * w[3];
}

/* Interval [lo, hi] of s such that base + s*dir stays within [fmin, fmax] element-wise
 * (starting from lo, hi given). Returns 0 if empty. */
static int feasible_interval(const double base[4], const double dir[4], double fmin, double fmax, double *lo,
                             double *hi)
{
    int i;
    for (i = 0; i < 4; ++i) {
        if (fabs(dir[i]) < 1e-15) {
            if (base[i] < fmin - 1e-12 || base[i] > fmax + 1e-12) return 0;
            continue;
        }
        {
            double s0 = (fmin - base[i]) / dir[i], s1 = (fmax - base[i]) / dir[i];
            double a = s0 < s1 ? s0 : s1, b = s0 < s1 ? s1 : s0;
            if (a > *lo) *lo = a;
            if (b < *hi) *hi = b;
        }
    }
    return *lo <= *hi;
}

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

static int range_ok(const ah_alloc_t *al) { return al->u_min >= 0.0 && al->u_min < al->u_max && al->u_max <= 100.0; }

double ah_alloc_throttle(const ah_alloc_t *al, double f, double battery_v)
{
    /* f = k_t (k_r u)^2, and with voltage compensation k_r scales with V / V_nominal */
    double kr = al->k_r, lo = 0.0, hi = 100.0;
    if (range_ok(al)) { lo = al->u_min; hi = al->u_max; }
    if (battery_v > 0.0 && al->battery_nominal > 0.0) kr *= battery_v / al->battery_nominal;
    if (!(f > 0.0)) return lo;
    return clampd(sqrt(f / al->k_t) / kr, lo, hi);
}

int ah_alloc_solve(const ah_alloc_t *al, const double wrench[4], double battery_v, ah_alloc_result_t *out)
{
    double w_rp[4], f_rp[4], f_thr[4], f_yaw[4], unit_t[4] = {1.0, 0.0, 0.0, 0.0}, yaw_only[4];
    double fmin, fmax, lo, hi, t_use, r = 1.0, s;
    int i, flags = 0;
    if (!al || !wrench || !out) return AH_ERR_ARG;
    if (!ah_all_finite(wrench, 4)) return AH_ERR_NONFINITE;
    if (!range_ok(al)) return AH_ERR_RANGE;
    fmax = al->f_max;
    if (battery_v > 0.0 && al->battery_nominal > 0.0) {
        double sc = battery_v / al->battery_nominal;
        fmax *= sc * sc; /* thrust at 100 % scales with (k_r V/V_nom)^2 */
    }
    /* the armed throttle range as thrusts, f = k_t (k_r u)^2 (eq 3.24) at the same k_r:
     * exactly [0, fmax] for the default 0..100 % */
    fmin = fmax * (al->u_min / 100.0) * (al->u_min / 100.0);
    fmax *= (al->u_max / 100.0) * (al->u_max / 100.0);

    w_rp[0] = 0.0; w_rp[1] = wrench[1]; w_rp[2] = wrench[2]; w_rp[3] = 0.0;
    yaw_only[0] = 0.0; yaw_only[1] = 0.0; yaw_only[2] = 0.0; yaw_only[3] = wrench[3];
    apply_inv(al, w_rp, f_rp);
    apply_inv(al, unit_t, f_thr);
    apply_inv(al, yaw_only, f_yaw);

    /* 1. roll/pitch with the collective thrust as free parameter: which T fit? */
    lo = -1e300; hi = 1e300;
    if (!feasible_interval(f_rp, f_thr, fmin, fmax, &lo, &hi)) {
        /* 2. roll/pitch alone do not fit at any thrust: scale them (bisection on r) */
        double rl = 0.0, rh = 1.0;
        int it;
        for (it = 0; it < 40; ++it) {
            double rm = 0.5 * (rl + rh), tmp[4];
            double l2 = -1e300, h2 = 1e300;
            for (i = 0; i < 4; ++i) tmp[i] = rm * f_rp[i];
            if (feasible_interval(tmp, f_thr, fmin, fmax, &l2, &h2)) rl = rm; else rh = rm;
        }
        r = rl;
        for (i = 0; i < 4; ++i) f_rp[i] *= r;
        lo = -1e300; hi = 1e300;
        if (!feasible_interval(f_rp, f_thr, fmin, fmax, &lo, &hi)) {
            /* a range so narrow that not even pure thrust fits the asymmetric geometry:
             * the thrust in the middle of what each rotor allows; the final clamp keeps
             * every rotor inside the range */
            double m = 0.5 * (lo + hi);
            lo = hi = m;
        }
        flags |= AH_ALLOC_RP_REDUCED;
    }
    t_use = clampd(wrench[0], lo, hi);
    if (t_use != wrench[0]) flags |= AH_ALLOC_THRUST_SHIFTED;
    for (i = 0; i < 4; ++i) f_rp[i] += t_use * f_thr[i];

    /* 3. as much of the yaw torque as still fits */
    lo = 0.0; hi = 1.0;
    s = feasible_interval(f_rp, f_yaw, fmin, fmax, &lo, &hi) ? hi : 0.0;
    /* lo > 0 cannot happen for a feasible base, but a rotor the thrust shift left at a
     * bound may sit a rounding error outside it: that must not cost the whole yaw
     * torque (the final clamp absorbs the rounding) */
    if (lo > 1e-9) s = 0.0;
    if (s < 1.0) flags |= AH_ALLOC_YAW_REDUCED;

    for (i = 0; i < 4; ++i) {
        out->f[i] = clampd(f_rp[i] + s * f_yaw[i], fmin, fmax);
        out->u[i] = ah_alloc_throttle(al, out->f[i], battery_v);
    }
    for (i = 0; i < 4; ++i)
        out->achieved[i] = al->a[i * 4] * out->f[0] + al->a[i * 4 + 1] * out->f[1] + al->a[i * 4 + 2] * out->f[2] +
                           al->a[i * 4 + 3] * out->f[3];
    out->flags = flags;
    return AH_OK;
}
