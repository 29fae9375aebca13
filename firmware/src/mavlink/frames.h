// frames.h — ENU/FLU (inside the stack, docs/conventions.md) <-> NED/FRD (MAVLink) at the message
// boundary: x_ned = y_enu, y_ned = x_enu, z_ned = -z_enu; FRD = FLU with y, z negated.
#pragma once

namespace ah::mav {

void enu_to_ned(const double enu[3], float ned[3]);
void ned_to_enu(const float ned[3], double enu[3]);
void flu_to_frd(const double flu[3], float frd[3]);
void frd_to_flu(const float frd[3], double flu[3]);
// q_ENU_FLU (body -> world) -> q_NED_FRD as MAVLink's ATTITUDE_QUATERNION wants, [w, x, y, z]
void quat_enu_flu_to_ned_frd(const double q_enu_flu[4], float q_ned_frd[4]);
// ZYX Euler angles of FRD in NED (VISION_POSITION_ESTIMATE roll, pitch, yaw) -> q_ENU_FLU
void euler_ned_frd_to_quat_enu_flu(double roll, double pitch, double yaw, double q_enu_flu[4]);
// ENU yaw (from x_E towards y_E) <-> NED yaw (from north towards east)
double yaw_ned_to_enu(double yaw_ned);

}  // namespace ah::mav
