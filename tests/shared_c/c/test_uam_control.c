/* test_uam_control.c — properties of the manipulator-aware controller
 * (ah_uam_ctrl.c) and the joint control (ah_arm_ctrl.c):
 *  - at rest at the setpoint the inverse-dynamics feed-forward is the weight m g
 *    and the moment of the arm's weight about the base CoM, computed here from the
 *    body CoMs of ah_kinematics (a separate module from the RNEA);
 *  - with the feed-forward off the torque request at rest is zero (rigid body);
 *  - the joint reference keeps its speed / acceleration limits, lands exactly on
 *    the target and never leaves the joint limits minus the margin;
 *  - goal currents invert the servo model (eq 4.5): ah_servo_torque(i) = tau;
 *  - NaN input is refused and leaves the controller state as it was. */
#include <string.h>

#include "ah_test.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_actuators.h"
#include "aerohook/ah_kinematics.h"
#include "aerohook/ah_math.h"
#include "aerohook/ah_uam_ctrl.h"

static void rest_state(double xi[9], double nu[8], double th1, double th2)
{
    int i;
    for (i = 0; i < 9; ++i) xi[i] = 0.0;
    for (i = 0; i < 8; ++i) nu[i] = 0.0;
    xi[2] = 1.0;
    xi[3] = 1.0;
    xi[7] = th1;
    xi[8] = th2;
}

static void setpoint_at(ah_uam_setpoint_t *sp, const double xi[9])
{
    int i;
    for (i = 0; i < 3; ++i) { sp->p[i] = xi[i]; sp->v[i] = sp->a[i] = 0.0; }
    sp->yaw = 0.0;
    sp->joint_target[0] = xi[7];
    sp->joint_target[1] = xi[8];
}

static void check_rest_feed_forward(const ah_vehicle_t *p, ah_uam_ctrl_t *c, ah_uam_state_t *s, ah_kin_t *k)
{
    double xi[9], nu[8], moment[3] = {0.0, 0.0, 0.0}, m_tot = 0.0;
    ah_uam_setpoint_t sp;
    ah_uam_output_t out;
    int b, i;
    rest_state(xi, nu, 0.4, 0.9);
    setpoint_at(&sp, xi);
    ah_uam_reset(s);
    AH_CHECK(ah_uam_step(c, s, &sp, xi, nu, 0.002, 0.0, &out) == AH_OK);
    AH_CHECK(ah_kinematics(p, xi, k) == AH_OK);
    for (b = 0; b < AH_NUM_BODIES; ++b) m_tot += p->bodies[b].mass;
    for (b = 1; b < AH_NUM_BODIES; ++b) {
        /* moment of body b's weight about the base CoM (level base: {B} = {W} axes) */
        double w[3] = {0.0, 0.0, -p->bodies[b].mass * p->gravity}, r[3], t[3];
        for (i = 0; i < 3; ++i) r[i] = k->com_L0[3 * b + i];
        ah_v3_cross(r, w, t);
        for (i = 0; i < 3; ++i) moment[i] += t[i];
    }
    /* the rotors must carry the weight and cancel the arm's moment */
    AH_CHECK_NEAR(out.wrench[0], m_tot * p->gravity, 1e-9);
    for (i = 0; i < 3; ++i) AH_CHECK_NEAR(out.wrench[1 + i], -moment[i], 1e-12);
    AH_CHECK(fabs(moment[0]) + fabs(moment[1]) > 1e-3); /* the pose really has a moment */
    AH_CHECK_NEAR(out.u_ff[0], 0.0, 1e-12);
    AH_CHECK_NEAR(out.u_ff[1], 0.0, 1e-12);
    /* joint 2 holds link 2 against gravity: torque = -(moment about the joint axis),
     * so its goal current is non-zero and past the deadband */
    AH_CHECK(fabs(out.joint_torque[1]) > 1e-3);
    AH_CHECK_NEAR(ah_servo_torque(p, out.joint_current[1], 1), out.joint_torque[1], 1e-12);
    AH_CHECK(out.alloc_flags == 0);

    /* feed-forward off: thrust still m g, torque request zero at rest */
    c->ff = 0;
    ah_uam_reset(s);
    AH_CHECK(ah_uam_step(c, s, &sp, xi, nu, 0.002, 0.0, &out) == AH_OK);
    AH_CHECK_NEAR(out.wrench[0], m_tot * p->gravity, 1e-9);
    for (i = 0; i < 3; ++i) AH_CHECK_NEAR(out.wrench[1 + i], 0.0, 1e-12);
    for (i = 0; i < AH_NV; ++i) AH_CHECK(out.u_ff[i] == 0.0);
    c->ff = AH_UAM_FF_BASE | AH_UAM_FF_JOINT;
}

static void check_trajectory(const ah_uam_ctrl_t *c)
{
    ah_arm_traj_t t;
    double target[2] = {-2.5, 9.0}, theta[2] = {0.3, 0.0}, v_prev[2] = {0.0, 0.0}, hi = 0.0;
    int k, j, ok_v = 1, ok_a = 1, flags = 0;
    const ah_arm_gains_t *g = &c->arm;
    t.initialized = 0;
    for (k = 0; k < 2000; ++k) {
        AH_CHECK(ah_arm_traj_step(g, &t, target, theta, 0.002, &flags) == AH_OK);
        for (j = 0; j < 2; ++j) {
            if (fabs(t.vel[j]) > g->vel_max[j] + 1e-12) ok_v = 0;
            if (fabs(t.vel[j] - v_prev[j]) > g->acc_max[j] * 0.002 + 1e-12) ok_a = 0;
            v_prev[j] = t.vel[j];
        }
        if (t.pos[1] > hi) hi = t.pos[1];
    }
    AH_CHECK(ok_v);
    AH_CHECK(ok_a);
    AH_CHECK(flags & AH_ARM_TARGET_CLAMPED);
    AH_CHECK(t.pos[0] == -2.5);                                   /* landed exactly */
    AH_CHECK(t.vel[0] == 0.0 && t.vel[1] == 0.0);
    AH_CHECK(t.pos[1] == g->joint_max[1] - g->limit_margin);      /* clamped target */
    AH_CHECK(hi <= g->joint_max[1] - g->limit_margin);            /* never beyond it */
}

static void check_currents(const ah_vehicle_t *p, const ah_uam_ctrl_t *c)
{
    ah_arm_gains_t g = c->arm;
    double tau[2] = {0.3, -0.02}, cur[2], big[2] = {5.0, -5.0};
    int flags = 0;
    g.friction_comp = 0;
    AH_CHECK(ah_arm_current(p, &g, tau, NULL, cur, &flags) == AH_OK);
    AH_CHECK_NEAR(ah_servo_torque(p, cur[0], 1), tau[0], 1e-12);
    AH_CHECK_NEAR(ah_servo_torque(p, cur[1], 1), tau[1], 1e-12);
    AH_CHECK(flags == 0);
    AH_CHECK(ah_arm_current(p, &g, big, NULL, cur, &flags) == AH_OK);
    AH_CHECK(cur[0] == g.current_max[0] && cur[1] == -g.current_max[1]);
    AH_CHECK(flags & AH_ARM_CURRENT_CLAMPED);
}

static void check_nan(ah_uam_ctrl_t *c, ah_uam_state_t *s)
{
    double xi[9], nu[8];
    ah_uam_setpoint_t sp;
    ah_uam_output_t out, out2;
    ah_uam_state_t before;
    rest_state(xi, nu, 0.1, 0.2);
    setpoint_at(&sp, xi);
    sp.p[0] += 0.5;
    ah_uam_reset(s);
    AH_CHECK(ah_uam_step(c, s, &sp, xi, nu, 0.002, 0.0, &out) == AH_OK);
    before = *s;
    out2 = out;
    nu[4] = NAN;
    AH_CHECK(ah_uam_step(c, s, &sp, xi, nu, 0.002, 0.0, &out) == AH_ERR_NONFINITE);
    nu[4] = 0.0;
    sp.joint_target[1] = INFINITY;
    AH_CHECK(ah_uam_step(c, s, &sp, xi, nu, 0.002, 0.0, &out) == AH_ERR_NONFINITE);
    sp.joint_target[1] = 0.2;
    AH_CHECK(ah_uam_step(c, s, &sp, xi, nu, 0.0, 0.0, &out) == AH_ERR_ARG);
    AH_CHECK(memcmp(&before, s, sizeof(before)) == 0);
    AH_CHECK(memcmp(&out2, &out, sizeof(out)) == 0);
}

void ah_suite_uam_control(void)
{
    static ah_vehicle_t p; /* static: large for a Cortex-M stack */
    static ah_uam_ctrl_t c;
    static ah_uam_state_t s;
    static ah_kin_t k;
    ah_test_spec_vehicle(&p);
    AH_CHECK(ah_vehicle_check(&p) == AH_OK);
    AH_CHECK(ah_uam_init(&c, &p) == AH_OK);
    check_rest_feed_forward(&p, &c, &s, &k);
    check_trajectory(&c);
    check_currents(&p, &c);
    check_nan(&c, &s);
}
