// lockstep_pallet.h — the companion's pallet camera of the compiled lockstep stepper
// (lockstep_api.cpp): whether the pallet is in the down-looking camera's view, and the
// LANDING_TARGET frame it sends; with the small geometry both share.
#pragma once

#include <cstdint>

#include "aerohook/ah_world.h"
#include "lockstep_api.h"
#include "mavlink/mav.h"

namespace ah::lockstep {

// R(q)^T v for a quaternion [w, x, y, z], normalised first (Sitl's _world_to_body)
void world_to_body(const double q[4], const double v[3], double out[3]);

// a sender's own MAVLink 2 status (sequence only, unsigned), apart from the firmware's channels
mavlink_status_t sender(uint32_t seq);

// the pallet's marker plane seen from the body (FLU): in the camera's view; its range in *range
bool pallet_visible(const ah_lockstep_config_t &c, const ah_world_truth_t &tr, double *range);

// the LANDING_TARGET frame seen at t_us with the normals n[4], packed into out; its length
uint16_t pallet_frame(const ah_lockstep_config_t &c, const ah_world_truth_t &tr, double range, uint64_t t_us,
                      uint32_t seq, const double n[4], uint8_t *out);

}  // namespace ah::lockstep
