/* ah_plant_internal.h — the plant's right-hand side for the callers in shared_c/src/sim
 * that check their input once per step and evaluate the right-hand side several times
 * with it (ah_plant.c's integrators, ah_world.c's RK4 and truth). */
#ifndef AH_PLANT_INTERNAL_H
#define AH_PLANT_INTERNAL_H

#include "aerohook/ah_plant.h"

/* What the held input fixes for a whole step: the commanded rotor speeds (eq 3.24, the
 * throttle and battery voltage are held) and the joints' drive torque (the servo
 * command is held). */
typedef struct {
    double rotor_w_cmd[AH_NUM_ROTORS];
    double tau_motor[AH_NUM_JOINTS];
} ah_plant_hold_t;

/* A state's poses as ah_dyn_pose computes them: the base rotation R(q / |q|) and the
 * joints' rotations R_fix Rot_z(theta_k) in their parents. */
typedef struct {
    double R[9];
    double Rj[AH_NUM_JOINTS * 9];
} ah_plant_pose_t;

/* The input and configuration checks of ah_plant_eval / ah_plant_step; AH_OK or the
 * error code they return. */
int ah_plant_check_input(const ah_plant_config_t *cfg, const ah_plant_input_t *in);

/* The held part of an input that ah_plant_check_input accepted. */
int ah_plant_hold(const ah_vehicle_t *p, const ah_plant_config_t *cfg, const ah_plant_input_t *in,
                  ah_plant_hold_t *h);

/* The right-hand side at (xi, nu, rotor_w) with the step's held part h of in (in's
 * forces are read here, per evaluation). pose: xi's poses if the caller has them
 * (the dynamics kernel then runs on them), else NULL. tau_joint_add NULL: in->f_hook_W is mapped
 * as config.hook_force says; else the caller mapped its hook forces itself (a force at
 * a point: into in's f_ext_W and tau_ext_W, and these AH_NUM_JOINTS joint torques)
 * and in->f_hook_W is not read. No argument checks beyond what the dynamics kernel
 * checks (a state or force that is not finite gives AH_ERR_NONFINITE there). */
int ah_plant_rhs(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                 const ah_plant_input_t *in, const ah_plant_hold_t *h, const double xi[AH_NQ],
                 const double nu[AH_NV], const double rotor_w[AH_NUM_ROTORS], const ah_plant_pose_t *pose,
                 const double *tau_joint_add, ah_plant_eval_t *ev);

#endif
