// safety_api.cpp — see safety_api.h. The descent uses the nominal vehicle's geometry
// (ah_vehicle_default), as the flight application does.
#include "safety_api.h"

#include <new>

#include "app/vehicle_default.h"
#include "safety/land_detector.h"
#include "safety/level_descent.h"
#include "safety/sensor_monitor.h"

using namespace ah::safety;

extern "C" {

void ah_safety_sizes(ah_safety_sizes_t *out)
{
    out->monitor = sizeof(SensorMonitor);
    out->land = sizeof(LandDetector);
    out->descent = sizeof(LevelDescent);
}

void ah_safety_monitor_reset(void *m, uint32_t now_us) { (new (m) SensorMonitor())->reset(now_us); }

int ah_safety_monitor_imu(void *m, const double cfg[5], uint32_t now_us, int fresh, const double gyro[3],
                          const double accel[3])
{
    MonitorConfig c;
    c.imu_timeout_us = static_cast<uint32_t>(cfg[0]);
    c.stuck_us = static_cast<uint32_t>(cfg[1]);
    c.rate_max = cfg[2];
    c.tilt_max = cfg[3];
    c.servo_timeout_us = static_cast<uint32_t>(cfg[4]);
    SensorMonitor &s = *static_cast<SensorMonitor *>(m);
    s.imu(c, now_us, fresh != 0, gyro, accel);
    const MonitorState &st = s.state();
    return (st.imu_lost ? 1 : 0) | (st.imu_stuck ? 2 : 0) | (st.attitude_limit ? 4 : 0) | (st.servo_lost ? 8 : 0);
}

void ah_safety_land_reset(void *d) { new (d) LandDetector(); }

int ah_safety_land_update(void *d, const ah_safety_land_in_t *in, double *vz)
{
    LandConfig c;
    c.still_s = in->still_s;
    LandInputs i;
    i.dt = in->dt;
    i.armed = in->armed != 0;
    i.level_descent = in->level_descent != 0;
    i.thrust_frac = in->thrust_frac;
    i.cam_fresh = in->cam_fresh != 0;
    i.cam_z = in->cam_z;
    i.cam_age_s = in->cam_age_s;
    i.imu_ok = in->imu_ok != 0;
    for (int k = 0; k < 3; ++k) {
        i.accel[k] = in->accel[k];
        i.gyro[k] = in->gyro[k];
    }
    i.baro_fresh = in->baro_fresh != 0;
    i.baro_z = in->baro_z;
    i.baro_age_s = in->baro_fresh != 0 || in->baro_age_s > 0.0 ? in->baro_age_s : 1e9;
    LandDetector &ld = *static_cast<LandDetector *>(d);
    ld.update(c, i);
    *vz = ld.cam_vz();
    return (ld.landed() ? 1 : 0) | (ld.touchdown() ? 2 : 0) | (ld.descent_seen() ? 4 : 0);
}

void ah_safety_descent_reset(void *s) { new (s) LevelDescent(); }

int ah_safety_descent_step(void *s, const ah_safety_descent_in_t *in, float u[4])
{
    ah_vehicle_t v;
    ah_vehicle_default(&v);
    DescentConfig c;
    c.sink_speed = in->sink_speed;
    for (int k = 0; k < 12; ++k) c.rotor_pos[k] = v.rotor_pos[k];
    c.inertia[0] = v.bodies[0].inertia[0];
    c.inertia[1] = v.bodies[0].inertia[4];
    c.k_t = v.k_t;
    c.k_r = v.k_r;
    DescentInputs i;
    i.dt = in->dt;
    for (int k = 0; k < 4; ++k) {
        i.u_hover[k] = in->u_hover[k];
        i.cam_q[k] = in->cam_q[k];
    }
    i.cam_fresh = in->cam_fresh != 0;
    i.cam_age_s = in->cam_age_s;
    i.gyro_ok = in->gyro_ok != 0;
    for (int k = 0; k < 3; ++k) i.gyro[k] = in->gyro[k];
    i.landed = in->landed != 0;
    i.touchdown = in->touchdown != 0;
    i.vz_ok = in->vz_ok != 0;
    i.vz = in->vz;
    i.vxy[0] = in->vxy[0];
    i.vxy[1] = in->vxy[1];
    i.last_valid = in->last_valid != 0;
    i.hurry = in->hurry != 0;
    i.h_ground = in->hurry != 0 ? in->h_ground : -1.0;  // a zeroed struct: no ground known
    for (int k = 0; k < 4; ++k) i.last_q[k] = in->last_q[k];
    for (int k = 0; k < 3; ++k) {
        i.last_w[k] = in->last_w[k];
        i.last_bg[k] = in->last_bg[k];
    }
    LevelDescent &d = *static_cast<LevelDescent *>(s);
    d.step(c, i, u);
    return static_cast<int>(d.source());
}

}  // extern "C"
