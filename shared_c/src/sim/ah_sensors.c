/* ah_sensors.c — sensor models for simulation (see ah_sensors.h). */
#include "aerohook/ah_sensors.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

void ah_sens_default_imu(const ah_vehicle_t *v, ah_imu_model_t *m)
{
    m->gyro_noise_density = v->gyro_noise_density;
    m->accel_noise_density = v->accel_noise_density;
    m->gyro_bias_walk = v->gyro_bias_walk;
    m->accel_bias_walk = v->accel_bias_walk;
}

void ah_sens_default_enc(const ah_vehicle_t *v, ah_enc_model_t *m)
{
    m->counts = v->encoder_counts;
    m->rate_lsb = 0.229 * 6.283185307179586 / 60.0; /* XH430 present velocity unit */
    m->rate_sigma = 0.0;
}

void ah_sens_default_baro(ah_baro_model_t *m)
{
    m->sigma = 0.1;
    m->drift_walk = 0.002;
    m->datum = 100.0;
}

void ah_sens_default_mag(ah_mag_model_t *m)
{
    m->field_W[0] = 0.0; /* ENU: north is +y, field dips down */
    m->field_W[1] = 0.2;
    m->field_W[2] = -0.43;
    m->sigma = 0.005;
}

void ah_sens_default_cam(const ah_vehicle_t *v, ah_cam_model_t *m)
{
    int i;
    m->pos_sigma = 0.01;
    m->att_sigma = 0.01;
    m->p_drop = 0.0;
    m->p_flip = 0.0;
    for (i = 0; i < 3; ++i) {
        m->camera_pos_B[i] = v->camera_pos_B[i];
        m->marker_p_W[i] = 0.0;
    }
    for (i = 0; i < 4; ++i) {
        m->camera_q_BC[i] = v->camera_q_BC[i];
        m->marker_q_WM[i] = i == 0 ? 1.0 : 0.0;
    }
}

void ah_sens_imu(const ah_imu_model_t *m, ah_imu_state_t *s, ah_rng_t *r, const double omega_B[3],
                 const double f_B[3], double dt, double gyro[3], double accel[3])
{
    /* a white density sampled at 1/dt has standard deviation density / sqrt(dt) */
    double sg = m->gyro_noise_density / sqrt(dt), sa = m->accel_noise_density / sqrt(dt);
    double wg = m->gyro_bias_walk * sqrt(dt), wa = m->accel_bias_walk * sqrt(dt);
    int i;
    for (i = 0; i < 3; ++i) {
        gyro[i] = omega_B[i] + s->b_g[i] + sg * ah_rng_normal(r);
        accel[i] = f_B[i] + s->b_a[i] + sa * ah_rng_normal(r);
    }
    for (i = 0; i < 3; ++i) {
        s->b_g[i] += wg * ah_rng_normal(r);
        s->b_a[i] += wa * ah_rng_normal(r);
    }
}

void ah_sens_encoders(const ah_enc_model_t *m, ah_rng_t *r, const double theta[2], const double theta_dot[2],
                      double theta_m[2], double theta_dot_m[2])
{
    double step = 6.283185307179586 / m->counts;
    int i;
    for (i = 0; i < 2; ++i) {
        double rate = theta_dot[i] + m->rate_sigma * ah_rng_normal(r);
        theta_m[i] = floor(theta[i] / step + 0.5) * step;
        theta_dot_m[i] = m->rate_lsb > 0.0 ? floor(rate / m->rate_lsb + 0.5) * m->rate_lsb : rate;
    }
}

double ah_sens_baro(const ah_baro_model_t *m, double *drift, ah_rng_t *r, double z_W, double dt)
{
    *drift += m->drift_walk * sqrt(dt) * ah_rng_normal(r);
    return m->datum + z_W + *drift + m->sigma * ah_rng_normal(r);
}

void ah_sens_mag(const ah_mag_model_t *m, ah_rng_t *r, const double q_WB[4], double m_B[3])
{
    int i;
    ah_quat_rotate_inv(q_WB, m->field_W, m_B);
    for (i = 0; i < 3; ++i) m_B[i] += m->sigma * ah_rng_normal(r);
}

int ah_sens_camera(const ah_cam_model_t *m, ah_rng_t *r, const double p_W[3], const double q_WB[4],
                   double p_WC[3], double q_WC[4])
{
    double lever[3], pc[3], qc[4], qcc[4], q_CM[4], p_CM[3], d[3], rv[3], dq[4];
    static const double flip_x[4] = {0.0, 1.0, 0.0, 0.0}; /* pi about the marker's x axis */
    int i, flipped = 0;
    if (ah_rng_uniform(r) < m->p_drop) return AH_CAM_DROPPED;
    /* true camera pose */
    ah_quat_rotate(q_WB, m->camera_pos_B, lever);
    for (i = 0; i < 3; ++i) pc[i] = p_W[i] + lever[i];
    ah_quat_mul(q_WB, m->camera_q_BC, qc);
    if (ah_rng_uniform(r) < m->p_flip) {
        /* what the camera sees: the marker's pose in {C} */
        ah_quat_conj(qc, qcc);
        ah_quat_mul(qcc, m->marker_q_WM, q_CM);
        for (i = 0; i < 3; ++i) d[i] = m->marker_p_W[i] - pc[i];
        ah_quat_rotate_inv(qc, d, p_CM);
        /* the ambiguous solution: the marker's z axis flipped, its centre unchanged */
        ah_quat_mul(q_CM, flip_x, q_CM);
        /* the camera pose computed back from it: q_WC = q_WM q_CM^-1, p_WC = p_WM - R_WC p_CM */
        ah_quat_conj(q_CM, qcc);
        ah_quat_mul(m->marker_q_WM, qcc, qc);
        ah_quat_rotate(qc, p_CM, d);
        for (i = 0; i < 3; ++i) pc[i] = m->marker_p_W[i] - d[i];
        flipped = 1;
    }
    for (i = 0; i < 3; ++i) {
        p_WC[i] = pc[i] + m->pos_sigma * ah_rng_normal(r);
        rv[i] = m->att_sigma * ah_rng_normal(r);
    }
    ah_quat_from_rotvec(rv, dq);
    ah_quat_mul(qc, dq, q_WC);
    ah_quat_normalize(q_WC);
    return flipped ? AH_CAM_FLIPPED : AH_CAM_GOOD;
}
