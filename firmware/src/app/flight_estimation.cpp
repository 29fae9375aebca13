// flight_estimation.cpp — the estimation phase of a FlightApp pass: magnetometer
// and barometer aiding at their rates, the estimator's result counters, and the
// state (xi, nu) the controller flies on (the estimate, or an external state from
// the host).
#include "app/flight_app.h"

#include <cmath>

#include "app/flight_app_internal.h"

namespace ah::app {

void FlightApp::aiding_task(uint32_t now_us)
{
    const sensors::HubOutput &o = hub_.output();
    if (due(now_us, next_mag_us_) && o.mag_sel.active != sensors::Source::none && o.mag.t_us != last_mag_t_) {
        next_mag_us_ = now_us + cfg_.rates.mag_us;
        last_mag_t_ = o.mag.t_us;
        precal_.add_mag(o.mag.field, now_us);  // a running collection takes the raw field
        double field[3];
        correct_mag(o.mag.field, field);  // CAL_MAG_*: soft_iron (raw - offset)
        const int rc = ah_est_update_mag(&est_, &est_p_, field);
        if (rc == AH_OK) ++cnt_.mag_updates;
        count(rc);
    }
    if (due(now_us, next_baro_us_) && o.baro_sel.active != sensors::Source::none && o.baro.t_us != last_baro_t_ &&
        o.baro.pressure_pa > 0.0) {
        next_baro_us_ = now_us + cfg_.rates.baro_us;
        last_baro_t_ = o.baro.t_us;
        const int rc = ah_est_update_baro(&est_, &est_p_, pressure_altitude(o.baro.pressure_pa, cfg_.sea_level_pa));
        if (rc == AH_OK) ++cnt_.baro_updates;
        count(rc);
    }
}

void FlightApp::count(int rc)
{
    if (rc == AH_EST_GATED) ++cnt_.est_gated;
    else if (rc < 0) ++cnt_.est_invalid;
}

void FlightApp::current_state(double xi[AH_NQ], double nu[AH_NV]) const
{
    if (source_ == StateSource::External) {
        for (int i = 0; i < AH_NQ; ++i) xi[i] = ext_xi_[i];
        for (int i = 0; i < AH_NV; ++i) nu[i] = ext_nu_[i];
        return;
    }
    for (int i = 0; i < 3; ++i) {
        xi[i] = est_.x[AH_EST_POS + i];
        nu[i] = est_.x[AH_EST_VEL + i];
        nu[3 + i] = est_.omega_hat[i];
    }
    for (int i = 0; i < 4; ++i) xi[3 + i] = est_.q[i];
    for (int j = 0; j < 2; ++j) {
        xi[7 + j] = est_.x[AH_EST_TH + j];
        nu[6 + j] = est_.x[AH_EST_THD + j];
    }
}

void FlightApp::set_external_state(const double xi[AH_NQ], const double nu[AH_NV])
{
    for (int i = 0; i < AH_NQ; ++i) ext_xi_[i] = xi[i];
    for (int i = 0; i < AH_NV; ++i) ext_nu_[i] = nu[i];
}

}  // namespace ah::app
