// xh430.h — the XH430-W210-R control table (ROBOTIS e-manual, XH430-W210) and the conversions
// between its raw units and SI, including the servo torque model with deadband.
#pragma once

#include <cstdint>

namespace ah::dxl::xh430 {

constexpr uint16_t kModelNumber = 1010;

// EEPROM (writable only with Torque Enable = 0)
constexpr uint16_t kAddrModelNumber = 0;
constexpr uint16_t kAddrId = 7;
constexpr uint16_t kAddrBaudRate = 8;
constexpr uint16_t kAddrReturnDelay = 9;     // 2 us per unit
constexpr uint16_t kAddrOperatingMode = 11;
constexpr uint16_t kAddrCurrentLimit = 38;
// RAM
constexpr uint16_t kAddrTorqueEnable = 64;
constexpr uint16_t kAddrStatusReturnLevel = 68;
constexpr uint16_t kAddrHardwareError = 70;
constexpr uint16_t kAddrGoalCurrent = 102;   // int16, +-Current Limit
constexpr uint16_t kAddrPresentCurrent = 126;   // int16
constexpr uint16_t kAddrPresentVelocity = 128;  // int32
constexpr uint16_t kAddrPresentPosition = 132;  // int32
constexpr uint16_t kAddrPresentVoltage = 144;   // uint16
constexpr uint16_t kAddrPresentTemperature = 146;  // uint8

// The 200 Hz sync read takes the contiguous block Present Current .. Present
// Temperature (126..146, 21 bytes; it includes the two trajectory words, which is
// cheaper than a second read).
constexpr uint16_t kStateAddr = kAddrPresentCurrent;
constexpr uint16_t kStateLen = kAddrPresentTemperature + 1 - kAddrPresentCurrent;

constexpr uint8_t kModeCurrent = 0;
constexpr uint16_t kDefaultCurrentLimit = 648;
constexpr uint8_t kBaudCode4M = 6;  // 4.5 Mbps (code 7) cannot be made by the Teensy 4 LPUART

// Raw units (ROBOTIS e-manual XH430-W210 control table, Dynamixel2Arduino)
constexpr double kAmpPerUnit = 2.69e-3;
constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerCount = 2.0 * kPi / 4096.0;
constexpr double kRadPerSecPerUnit = 0.229 * 2.0 * kPi / 60.0;  // 0.229 rpm
constexpr double kVoltPerUnit = 0.1;
constexpr double kCelsiusPerUnit = 1.0;

// Servo torque from armature current with the deadband: tau = k_m i + iota where
// that has the sign of i, else 0 (eqs 3.39, 4.4, 4.5; applied symmetrically for
// negative currents, iota < 0 being the deadband).
double torque_from_current(double current_a, double k_m, double iota);
// The inverse used to command a torque: the current whose torque is tau (0 for 0).
double current_for_torque(double torque_nm, double k_m, double iota);

// Goal Current register value for a current, rounded and clamped to +-limit.
int16_t goal_current_raw(double current_a, uint16_t limit_raw);

}  // namespace ah::dxl::xh430
