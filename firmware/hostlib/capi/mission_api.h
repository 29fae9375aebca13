/* mission_api.h — extern "C" surface of the pick-and-place mission (firmware/src/mission/,
 * wrapped by mission_api.cpp) in the firmware host library (libah_fw.so). The description
 * is the mission's own C struct (mission/mission_description.h); the config, input and
 * output structs are plain C mirrors of the C++ ones (mission_api.cpp pins their layouts
 * and copies field by field, so the C++ side may grow without silently breaking cffi);
 * the Mission lives in caller memory (ahmis_size()). host/aerohook/fw/mission.py reads
 * this header and the firmware headers it includes (aerohook.fw.fwlib.header_cdef): keep
 * them plain C (no macros, no inline functions). */
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "mission/mission_description.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef ah_mission_description_t ahmis_description_t;

typedef struct {
    double tol_pos, tol_vel, fine_pos, fine_vel, fine_dwell, carry_dwell, hook_dwell, joint_tol, timeout_margin,
        catch_wait, hold_s, land_speed, link_timeout, load_tau, load_fraction, landed_vz, landed_time, gravity,
        clear_radius, clear_climb;
} ahmis_config_t;

typedef struct {
    uint64_t now_us;
    double pos[3], vel[3], joints[2];
    int est_ok, link_ok;
    double thrust_z, accel_z;
    int load_flag;
} ahmis_input_t;

typedef struct {
    double pos[3], vel[3], yaw, joints[2];
    int phase, abort_cause, armed, loaded, success;
    double load_mass;
} ahmis_output_t;

size_t ahmis_size(void);
void ahmis_default_description(ahmis_description_t *out);
void ahmis_default_config(ahmis_config_t *out);
void ahmis_init(void *mem, const ahmis_config_t *cfg);
int ahmis_valid(const ahmis_description_t *d);
/* 0 ok, 1 busy, 2 bad description, 3 not ready (estimate invalid or link down) */
int ahmis_start(void *mem, const ahmis_description_t *d, const ahmis_input_t *in);
void ahmis_abort(void *mem);
void ahmis_step(void *mem, const ahmis_input_t *in, ahmis_output_t *out);
void ahmis_output(const void *mem, ahmis_output_t *out);
/* names of ah::mission::Phase / Abort values (static strings) */
const char *ahmis_phase_name(int p);
const char *ahmis_abort_name(int a);

#ifdef __cplusplus
}
#endif
