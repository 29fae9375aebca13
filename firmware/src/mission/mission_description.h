/* mission_description.h — the pick-and-place mission's description, declared once:
 * the mission (mission.h: Description adds the defaults), the MAVLink upload
 * (mavlink/vehicle_io.h: the fields AH_PICK_PLACE_MISSION carries), the host C API
 * (firmware/hostlib/capi/mission_api.h) and Python (aerohook.fw.mission reads this
 * header through cffi) all use this struct. Plain C: no macros, no functions.
 * Positions in {W} (ENU) [m]; pallet / place: the bottom centre. */
#pragma once

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ah_mission_description {
    double pallet[3];
    double pallet_yaw;   /* [rad], the loop spans x_P */
    double place[3];
    double cruise_alt;   /* base CoM height for transits, empty [m] */
    double carry_alt;    /* base CoM height while carrying [m] */
    double speed_xy;     /* [m/s] */
    double speed_z;      /* climb / descent [m/s] */
    double speed_hook;   /* descent onto the loop, lift, set-down [m/s] */
    double hook_drop;    /* hook below the base CoM with the arm hanging (l0 + l1 + l2) [m] */
    double hook_in_loop; /* hook height above the pallet bottom inside the loop [m] */
    double pallet_mass;  /* [kg] */
    double stow_angle;   /* joint 2 while empty in transit [rad] (hook towards -x_B) */
    double joint_rate;   /* joint target slew [rad/s] */
} ah_mission_description_t;

#ifdef __cplusplus
}
#endif
