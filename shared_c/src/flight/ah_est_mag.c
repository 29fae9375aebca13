/* ah_est_mag.c — magnetometer heading.
 *
 * Only the heading is used (the field's magnitude and dip vary with the site and
 * with the motors' currents). For sigma point i the measured field is rotated into
 * {W} with that sigma point's attitude, m_W = R(q_i) m_B, and the predicted
 * measurement is the angle of its horizontal part from the reference field's,
 * h_i = wrap(atan2(m_W,y, m_W,x) - atan2(ref_y, ref_x)); the measurement itself is
 * zero (a correct attitude lines the two up). Angles are unwrapped about sigma
 * point 0 before the unscented mean so that +-pi never averages to 0. h depends on
 * the attitude alone, so only the 7 sigma points that move it are evaluated (the
 * other 32 repeat h_0; ah_est_ut_update_lead). */
#include "ah_est_internal.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

static double wrap_pi(double a)
{
    while (a > 3.141592653589793) a -= 6.283185307179586;
    while (a < -3.141592653589793) a += 6.283185307179586;
    return a;
}

int ah_est_update_mag(ah_est_t *e, const ah_est_params_t *p, const double m_B[3])
{
    double zsig[7], ref, z, r, h0 = 0.0, nm;
    int i, st;
    if (!e || !p || !m_B) return AH_ERR_ARG;
    if (!ah_all_finite(m_B, 3)) return ah_est_reject_input(e, AH_EST_MAG, AH_ERR_NONFINITE);
    nm = ah_v3_norm(m_B);
    if (!(nm > 1e-9) || nm > 1e9) return ah_est_reject_input(e, AH_EST_MAG, AH_ERR_RANGE);
    ref = atan2(p->mag_ref_W[1], p->mag_ref_W[0]);
    st = ah_est_sigma_lead(e, p, 3);
    if (st != AH_OK) return st;
    for (i = 0; i < 7; ++i) {
        double m_W[3], h;
        ah_quat_rotate(e->qsig + 4 * i, m_B, m_W);
        if (hypot(m_W[0], m_W[1]) < 1e-3 * nm) /* field (almost) vertical: no heading */
            return ah_est_reject_input(e, AH_EST_MAG, AH_ERR_SINGULAR);
        h = wrap_pi(atan2(m_W[1], m_W[0]) - ref);
        if (i == 0) h0 = h;
        zsig[i] = h0 + wrap_pi(h - h0);
    }
    z = 0.0; /* innovation -mean: |h0| <= pi, so already the short way round */
    r = p->mag_heading_sigma * p->mag_heading_sigma;
    return ah_est_ut_update_lead(e, p, 3, 1, zsig, &z, &r, p->gate_mag, AH_EST_MAG);
}
