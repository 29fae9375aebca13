/* ah_alloc.h — control allocation for the real (asymmetric) rotor geometry.
 *
 * Body collective thrust T (along +z_B) and body torques tau = [tx, ty, tz] about
 * the base CoM -> four rotor thrusts f_i, then thrust -> throttle by inverting
 * f = k_t (k_r u)^2 (eqs 3.23-3.24). Rotor i at s_i = (x_i, y_i, z_i) gives torque
 * s_i x [0, 0, f_i] = [y_i f_i, -x_i f_i, 0] and yaw torque -d_i (k_tau/k_t) f_i
 * (rotor convention of docs/conventions.md), so [T, tau] = A f with a 4x4 A built from ah_vehicle_t.
 *
 * Saturation (every f_i in [f(u_min), f(u_max)], the thrusts of the armed throttle
 * range at the battery-scaled k_r; [0, f_max] by default) is resolved in priority
 * order: roll and pitch torques are kept, then collective thrust (shifted only as
 * far as roll and pitch need), then yaw (scaled down first). Only when roll/pitch
 * alone cannot fit are they scaled, keeping their direction. */
#ifndef AH_ALLOC_H
#define AH_ALLOC_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bits of ah_alloc_result_t.flags */
#define AH_ALLOC_YAW_REDUCED 1
#define AH_ALLOC_THRUST_SHIFTED 2
#define AH_ALLOC_RP_REDUCED 4

typedef struct {
    double a[16];      /* [T, tx, ty, tz] = A f, row-major */
    double a_inv[16];  /* f = A^-1 [T, tx, ty, tz] */
    double f_max;      /* thrust of one rotor at 100 % throttle and nominal voltage [N] */
    double k_t, k_r, battery_nominal;
    /* armed throttle range [%] (parameters ESC_THR_MIN / ESC_THR_MAX): ah_alloc_init
     * sets 0 and 100; ah_alloc_solve needs 0 <= u_min < u_max <= 100 */
    double u_min, u_max;
} ah_alloc_t;

typedef struct {
    double f[AH_NUM_ROTORS];  /* rotor thrusts [N] */
    double u[AH_NUM_ROTORS];  /* throttles [%], 0..100 */
    double achieved[4];       /* [T, tx, ty, tz] actually produced = A f */
    int flags;                /* AH_ALLOC_* bits */
} ah_alloc_result_t;

/* Builds A and its inverse from the rotor geometry; AH_ERR_SINGULAR when the
 * geometry cannot produce independent thrust, roll, pitch and yaw. */
int ah_alloc_init(ah_alloc_t *al, const ah_vehicle_t *p);
/* wrench = [T, tx, ty, tz]; battery_v <= 0 disables the voltage compensation
 * (k_r is taken at its identified nominal voltage, eq 3.24). Every throttle lands in
 * [u_min, u_max]; AH_ERR_RANGE (out untouched) when that range is not as above. */
int ah_alloc_solve(const ah_alloc_t *al, const double wrench[4], double battery_v, ah_alloc_result_t *out);
/* Throttle [%] that gives thrust f [N], clamped to [u_min, u_max] (to 0..100 when
 * that range is invalid); f <= 0 or NaN gives the lower end. */
double ah_alloc_throttle(const ah_alloc_t *al, double f, double battery_v);

#ifdef __cplusplus
}
#endif
#endif /* AH_ALLOC_H */
