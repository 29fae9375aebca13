/* test_actuators.c — rotor, drag and servo models against hand physics: thrust and
 * moment sums written out term by term, throttle round trips, the exponential
 * lag, the eq 4.5 deadband, friction and limit signs, and the failure paths. */
#include "ah_test.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_actuators.h"
#include "aerohook/ah_rotation.h"

static void test_wrench(const ah_vehicle_t *p)
{
    double w[4] = {610.0, 590.0, 605.0, 598.0}, f[3], t[3], fz = 0.0, mx = 0.0, my = 0.0, mz = 0.0;
    int i;
    ah_rotor_wrench(p, w, f, t);
    for (i = 0; i < 4; ++i) {
        double fi = p->k_t * w[i] * w[i];
        fz += fi;
        mx += p->rotor_pos[3 * i + 1] * fi;  /* y * f_z */
        my += -p->rotor_pos[3 * i + 0] * fi; /* -x * f_z */
        mz += -p->rotor_spin[i] * p->k_tau * w[i] * w[i];
    }
    AH_CHECK_NEAR(f[0], 0.0, 0.0);
    AH_CHECK_NEAR(f[1], 0.0, 0.0);
    AH_CHECK_NEAR(f[2], fz, 1e-12);
    AH_CHECK_NEAR(t[0], mx, 1e-14);
    AH_CHECK_NEAR(t[1], my, 1e-14);
    AH_CHECK_NEAR(t[2], mz, 1e-14);
    /* CCW rotors (1, 2) alone turn the body clockwise: negative yaw */
    {
        double w1[4] = {600.0, 600.0, 0.0, 0.0};
        ah_rotor_wrench(p, w1, f, t);
        AH_CHECK(t[2] < 0.0);
    }
}

static void test_throttle(const ah_vehicle_t *p)
{
    double w[4] = {610.0, 590.0, 605.0, 598.0}, u[4], w2[4];
    /* throttle <-> speed round trip, with and without battery scaling */
    AH_CHECK(ah_rotor_throttle_for_speed(p, w, 14.8, u) == AH_OK);
    AH_CHECK(ah_rotor_speed_cmd(p, u, 14.8, w2) == AH_OK);
    AH_CHECK_ARRAY_NEAR(w2, w, 4, 1e-9);
    {
        double u51[4] = {51.0, 51.0, 51.0, 51.0}, wn[4], wl[4];
        AH_CHECK(ah_rotor_speed_cmd(p, u51, 0.0, wn) == AH_OK);
        AH_CHECK_NEAR(wn[0], 11.783 * 51.0, 1e-12);
        AH_CHECK(ah_rotor_speed_cmd(p, u51, 12.0, wl) == AH_OK);
        AH_CHECK_NEAR(wl[0], wn[0] * 12.0 / 16.0, 1e-12);
        u51[2] = 100.5;
        wl[2] = -7.0;
        AH_CHECK(ah_rotor_speed_cmd(p, u51, 0.0, wl) == AH_ERR_RANGE);
        AH_CHECK_NEAR(wl[2], -7.0, 0.0);
        u51[2] = NAN;
        AH_CHECK(ah_rotor_speed_cmd(p, u51, 0.0, wl) == AH_ERR_NONFINITE);
    }
}

static void test_lag(const ah_vehicle_t *p)
{
    double cmd[4] = {600.0, 500.0, 0.0, 100.0}, w[4] = {0.0, 0.0, 0.0, 0.0}, rate[4];
    int k;
    ah_rotor_lag_rate(p, cmd, w, rate);
    AH_CHECK_NEAR(rate[0], 600.0 / 0.03, 1e-9);
    for (k = 0; k < 30; ++k) AH_CHECK(ah_rotor_lag_step(p, cmd, 0.001, w) == AH_OK);
    /* after one time constant: 1 - 1/e of the step */
    AH_CHECK_NEAR(w[0], 600.0 * (1.0 - exp(-1.0)), 1e-9);
    AH_CHECK_NEAR(w[1], 500.0 * (1.0 - exp(-1.0)), 1e-9);
    AH_CHECK(ah_rotor_lag_step(p, cmd, -1.0, w) == AH_ERR_RANGE);
}

static void test_servo(const ah_vehicle_t *p)
{
    /* eq 4.5: zero inside the deadband |i| <= 0.05 / 1.402, affine outside */
    AH_CHECK_NEAR(ah_servo_torque(p, 0.03, 1), 0.0, 0.0);
    AH_CHECK_NEAR(ah_servo_torque(p, -0.03, 1), 0.0, 0.0);
    AH_CHECK_NEAR(ah_servo_torque(p, 0.5, 1), 1.402 * 0.5 - 0.05, 1e-15);
    AH_CHECK_NEAR(ah_servo_torque(p, -0.5, 1), -(1.402 * 0.5 - 0.05), 1e-15);
    AH_CHECK_NEAR(ah_servo_torque(p, 0.5, 0), 0.701, 1e-15);
    AH_CHECK_NEAR(ah_servo_torque(p, ah_servo_current(p, 0.3, 1), 1), 0.3, 1e-15);
    AH_CHECK_NEAR(ah_servo_torque(p, ah_servo_current(p, -0.3, 1), 1), -0.3, 1e-15);
    /* friction opposes motion; the smoothed sign tends to the Coulomb level */
    AH_CHECK(ah_joint_friction(p, 0.5, 0.05) < 0.0);
    AH_CHECK(ah_joint_friction(p, -0.5, 0.05) > 0.0);
    AH_CHECK_NEAR(ah_joint_friction(p, 0.0, 0.05), 0.0, 0.0);
    AH_CHECK_NEAR(ah_joint_friction(p, 2.0, 1e-4), -(0.02 + 0.01 * 2.0), 1e-12);
    AH_CHECK_NEAR(ah_joint_friction(p, 2.0, 0.0), -(0.02 + 0.01 * 2.0), 1e-15);
    /* limits: zero inside, restoring outside, the damper never pulls into the stop */
    AH_CHECK_NEAR(ah_joint_limit_torque(p, 0, 2.9, 5.0, 20.0, 0.1), 0.0, 0.0);
    AH_CHECK_NEAR(ah_joint_limit_torque(p, 0, 3.01, 0.0, 20.0, 0.1), -0.2, 1e-12);
    AH_CHECK_NEAR(ah_joint_limit_torque(p, 1, -2.01, 0.0, 20.0, 0.1), 0.2, 1e-12);
    AH_CHECK_NEAR(ah_joint_limit_torque(p, 0, 3.001, -10.0, 20.0, 0.1), 0.0, 0.0);
    AH_CHECK_NEAR(ah_joint_limit_torque(p, 2, 9.0, 0.0, 20.0, 0.1), 0.0, 0.0);
}

static void test_drag(const ah_vehicle_t *p)
{
    /* yawed by +90 deg: world +x is body -y */
    double q[4] = {sqrt(0.5), 0.0, 0.0, sqrt(0.5)}, v[3] = {2.0, 0.0, -1.0}, f[3];
    ah_drag_body_force(p, q, v, f);
    AH_CHECK_NEAR(f[0], 0.0, 1e-15);
    AH_CHECK_NEAR(f[1], 0.2, 1e-15);
    AH_CHECK_NEAR(f[2], 0.15, 1e-15);
}

void ah_suite_actuators(void)
{
    ah_vehicle_t p;
    ah_test_spec_vehicle(&p);
    /* round joint limits so the stop checks below read plainly */
    p.joint_min[0] = -3.0;
    p.joint_max[0] = 3.0;
    p.joint_min[1] = -2.0;
    p.joint_max[1] = 2.0;
    test_wrench(&p);
    test_throttle(&p);
    test_lag(&p);
    test_servo(&p);
    test_drag(&p);
}
