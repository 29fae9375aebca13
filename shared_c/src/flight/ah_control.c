/* ah_control.c — cascaded position / attitude control (see ah_control.h). */
#include "aerohook/ah_control.h"
#include "aerohook/ah_control_defaults.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

int ah_ctrl_default_gains(const ah_vehicle_t *p, ah_ctrl_gains_t *g)
{
    int i;
    if (!p || !g) return AH_ERR_ARG;
    if (ah_vehicle_check(p) != AH_OK) return AH_ERR_RANGE;
    g->mass = ah_vehicle_total_mass(p);
    g->gravity = p->gravity;
    /* base inertia plus the hanging links as point masses on the z axis (their
     * own inertia is tiny); the arm's motion is handled by the dynamics feed-forward */
    for (i = 0; i < 9; ++i) g->inertia[i] = p->bodies[0].inertia[i];
    {
        double z1 = p->dh[0].d + p->bodies[1].com[2], z2 = p->dh[0].d - p->bodies[2].com[1];
        double m1 = p->bodies[1].mass, m2 = p->bodies[2].mass;
        g->inertia[0] += m1 * z1 * z1 + m2 * z2 * z2;
        g->inertia[4] += m1 * z1 * z1 + m2 * z2 * z2;
    }
    /* the gains are the flight tunables' defaults of params.toml (ah_control_defaults.h
     * is generated from it); the integrator clamps are not tunable */
    for (i = 0; i < 3; ++i) {
        g->att_p[i] = (i < 2) ? AH_CTRL_ATT_P_RP : AH_CTRL_ATT_P_Y;
        g->rate_p[i] = (i < 2) ? AH_CTRL_RATE_P_RP : AH_CTRL_RATE_P_Y;
        g->rate_i[i] = (i < 2) ? AH_CTRL_RATE_I_RP : AH_CTRL_RATE_I_Y;
        g->rate_d[i] = (i < 2) ? AH_CTRL_RATE_D_RP : AH_CTRL_RATE_D_Y;
        g->rate_i_limit[i] = (i < 2) ? 20.0 : 5.0;
        g->rate_max[i] = (i < 2) ? AH_CTRL_RATE_MAX_RP : AH_CTRL_RATE_MAX_Y;
        g->pos_p[i] = (i < 2) ? AH_CTRL_POS_P_XY : AH_CTRL_POS_P_Z;
        g->vel_p[i] = (i < 2) ? AH_CTRL_VEL_P_XY : AH_CTRL_VEL_P_Z;
        g->vel_i[i] = (i < 2) ? AH_CTRL_VEL_I_XY : AH_CTRL_VEL_I_Z;
        g->vel_i_limit[i] = (i < 2) ? 2.0 : 3.0;
    }
    g->vel_max_xy = AH_CTRL_VEL_MAX_XY;
    g->vel_max_z = AH_CTRL_VEL_MAX_Z;
    g->acc_max_xy = AH_CTRL_ACC_MAX_XY;
    g->tilt_max = AH_CTRL_TILT_MAX;
    g->thrust_min = 0.05 * g->mass * g->gravity;
    {
        double w = p->k_r * 100.0;
        g->thrust_max = 0.9 * 4.0 * p->k_t * w * w;
    }
    return AH_OK;
}

void ah_ctrl_reset(ah_ctrl_state_t *s)
{
    int i;
    for (i = 0; i < 3; ++i) s->rate_int[i] = s->vel_int[i] = s->omega_prev[i] = 0.0;
    s->have_prev = 0;
}

void ah_ctrl_attitude_error(const double q[4], const double q_des[4], double err_B[3])
{
    /* q_err = q* (x) q_des is the rotation from the current to the desired body
     * frame, expressed in {B}; its rotation vector (shortest way) is the error */
    double qc[4], qe[4];
    ah_quat_conj(q, qc);
    ah_quat_mul(qc, q_des, qe);
    ah_quat_to_rotvec(qe, err_B);
}

int ah_ctrl_rate_accel(const ah_ctrl_gains_t *g, ah_ctrl_state_t *s, const double q[4], const double q_des[4],
                       const double omega_B[3], const double *omega_ff, double dt, int saturated,
                       double alpha[3])
{
    double err[3], rate_sp[3];
    int i;
    if (!g || !s || !q || !q_des || !omega_B || !alpha || !(dt > 0.0)) return AH_ERR_ARG;
    if (!ah_all_finite(q, 4) || !ah_all_finite(q_des, 4) || !ah_all_finite(omega_B, 3) ||
        (omega_ff && !ah_all_finite(omega_ff, 3)))
        return AH_ERR_NONFINITE;
    ah_ctrl_attitude_error(q, q_des, err);
    for (i = 0; i < 3; ++i) {
        double e;
        rate_sp[i] = clampd(g->att_p[i] * err[i] + (omega_ff ? omega_ff[i] : 0.0), -g->rate_max[i], g->rate_max[i]);
        e = rate_sp[i] - omega_B[i];
        if (!saturated) /* conditional integration: no windup while the rotors saturate */
            s->rate_int[i] = clampd(s->rate_int[i] + g->rate_i[i] * e * dt, -g->rate_i_limit[i], g->rate_i_limit[i]);
        alpha[i] = g->rate_p[i] * e + s->rate_int[i];
        if (s->have_prev) alpha[i] -= g->rate_d[i] * (omega_B[i] - s->omega_prev[i]) / dt;
        s->omega_prev[i] = omega_B[i];
    }
    s->have_prev = 1;
    return AH_OK;
}

int ah_ctrl_attitude(const ah_ctrl_gains_t *g, ah_ctrl_state_t *s, const double q[4], const double q_des[4],
                     const double omega_B[3], const double *omega_ff, double dt, int saturated, double tau_B[3])
{
    double alpha[3], jw[3], gyro[3], ja[3];
    int st;
    if (!tau_B) return AH_ERR_ARG;
    st = ah_ctrl_rate_accel(g, s, q, q_des, omega_B, omega_ff, dt, saturated, alpha);
    if (st != AH_OK) return st;
    /* tau = J alpha + omega x J omega (Euler's equations) */
    ah_m3_mulv(g->inertia, alpha, ja);
    ah_m3_mulv(g->inertia, omega_B, jw);
    ah_v3_cross(omega_B, jw, gyro);
    ah_v3_add(ja, gyro, tau_B);
    return AH_OK;
}

int ah_ctrl_position(const ah_ctrl_gains_t *g, ah_ctrl_state_t *s, const ah_ctrl_pos_setpoint_t *sp,
                     const double p_W[3], const double v_W[3], const double q[4], double dt, int saturated,
                     double *thrust, double q_des[4])
{
    return ah_ctrl_position_ex(g, s, sp, p_W, v_W, q, dt, saturated, NULL, thrust, q_des, NULL);
}

int ah_ctrl_position_ex(const ah_ctrl_gains_t *g, ah_ctrl_state_t *s, const ah_ctrl_pos_setpoint_t *sp,
                        const double p_W[3], const double v_W[3], const double q[4], double dt, int saturated,
                        const double *f_extra_W, double *thrust, double q_des[4], double *acc_W)
{
    double v_sp[3], acc[3], f[3], zb[3], xc[3], yb[3], xb[3], r[9], zb_now[3], h, fz, hmax, n;
    int i;
    if (!g || !s || !sp || !p_W || !v_W || !q || !thrust || !q_des || !(dt > 0.0)) return AH_ERR_ARG;
    if (!ah_all_finite(p_W, 3) || !ah_all_finite(v_W, 3) || !ah_all_finite(q, 4) || !ah_all_finite(sp->p, 3) ||
        !ah_all_finite(sp->v, 3) || !ah_all_finite(sp->a, 3) || !isfinite(sp->yaw) ||
        (f_extra_W && !ah_all_finite(f_extra_W, 3)))
        return AH_ERR_NONFINITE;
    for (i = 0; i < 3; ++i) v_sp[i] = g->pos_p[i] * (sp->p[i] - p_W[i]) + sp->v[i];
    h = sqrt(v_sp[0] * v_sp[0] + v_sp[1] * v_sp[1]);
    if (h > g->vel_max_xy) { v_sp[0] *= g->vel_max_xy / h; v_sp[1] *= g->vel_max_xy / h; }
    v_sp[2] = clampd(v_sp[2], -g->vel_max_z, g->vel_max_z);
    for (i = 0; i < 3; ++i) {
        double e = v_sp[i] - v_W[i];
        if (!saturated)
            s->vel_int[i] = clampd(s->vel_int[i] + g->vel_i[i] * e * dt, -g->vel_i_limit[i], g->vel_i_limit[i]);
        acc[i] = g->vel_p[i] * e + s->vel_int[i] + sp->a[i];
    }
    h = sqrt(acc[0] * acc[0] + acc[1] * acc[1]);
    if (h > g->acc_max_xy) { acc[0] *= g->acc_max_xy / h; acc[1] *= g->acc_max_xy / h; }
    /* force the rotors must produce: m (a - g_W), g_W = [0, 0, -g] */
    for (i = 0; i < 3; ++i) f[i] = g->mass * acc[i] + (f_extra_W ? f_extra_W[i] : 0.0);
    f[2] += g->mass * g->gravity;
    fz = f[2] < 0.1 * g->mass * g->gravity ? 0.1 * g->mass * g->gravity : f[2];
    f[2] = fz;
    /* tilt limit: the horizontal part may be at most tan(tilt_max) of the vertical */
    hmax = fz * tan(g->tilt_max);
    h = sqrt(f[0] * f[0] + f[1] * f[1]);
    if (h > hmax) { f[0] *= hmax / h; f[1] *= hmax / h; }
    n = ah_v3_norm(f);
    ah_v3_scale(f, 1.0 / n, zb);
    /* desired attitude: z_B along f, x_B as close to the yaw heading as allowed */
    ah_v3_set(xc, cos(sp->yaw), sin(sp->yaw), 0.0);
    ah_v3_cross(zb, xc, yb);
    ah_v3_scale(yb, 1.0 / ah_v3_norm(yb), yb);
    ah_v3_cross(yb, zb, xb);
    for (i = 0; i < 3; ++i) { r[i * 3 + 0] = xb[i]; r[i * 3 + 1] = yb[i]; r[i * 3 + 2] = zb[i]; }
    ah_quat_from_mat(r, q_des);
    /* collective thrust: the part of f along the CURRENT body z axis */
    {
        double ez[3] = {0.0, 0.0, 1.0};
        ah_quat_rotate(q, ez, zb_now);
    }
    *thrust = clampd(ah_v3_dot(f, zb_now), g->thrust_min, g->thrust_max);
    if (acc_W) {
        for (i = 0; i < 3; ++i) acc_W[i] = (f[i] - (f_extra_W ? f_extra_W[i] : 0.0)) / g->mass;
        acc_W[2] -= g->gravity;
    }
    return AH_OK;
}
