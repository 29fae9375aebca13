// xh430_table.h — the XH430-W210-R control table (e-manual: addresses, sizes, access,
// initial values and ranges) and which item owns each byte (sim_fast_xh430.cpp, the only
// includer). Host-only C++.
#pragma once

#include <cstddef>
#include <cstdint>

#include "xh430_wire.h"

namespace ah::sim::xh430 {

// ------------------------------------------------------------------ control table (xh430._items)
struct Item {
    int addr, size;
    bool writable, eeprom;
    int64_t def, lo, hi;
    bool is_signed;
};
constexpr bool E = true, R = false;
constexpr int64_t kBig = 2147483647LL;
constexpr Item kItems[] = {
    {0, 2, false, E, 1010, 0, 65535, false},            // model_number
    {2, 4, false, E, 0, 0, 4294967295LL, false},         // model_information
    {6, 1, false, E, 48, 0, 255, false},                 // firmware_version
    {7, 1, true, E, 1, 0, 252, false},                   // id
    {8, 1, true, E, 1, 0, 7, false},                     // baud_rate
    {9, 1, true, E, 250, 0, 254, false},                 // return_delay_time
    {10, 1, true, E, 0, 0, 13, false},                   // drive_mode
    {11, 1, true, E, 3, 0, 16, false},                   // operating_mode
    {12, 1, true, E, 255, 0, 255, false},                // secondary_id
    {13, 1, true, E, 2, 1, 2, false},                    // protocol_type
    {20, 4, true, E, 0, -1044479, 1044479, true},        // homing_offset
    {24, 4, true, E, 10, 0, 1023, false},                // moving_threshold
    {31, 1, true, E, 80, 0, 100, false},                 // temperature_limit
    {32, 2, true, E, 160, 95, 160, false},               // max_voltage_limit
    {34, 2, true, E, 95, 95, 160, false},                // min_voltage_limit
    {36, 2, true, E, 885, 0, 885, false},                // pwm_limit
    {38, 2, true, E, 648, 0, 648, false},                // current_limit
    {40, 4, true, E, 32767, 0, 32767, false},            // acceleration_limit
    {44, 4, true, E, 360, 0, 1023, false},               // velocity_limit
    {48, 4, true, E, 4095, 0, 4095, false},              // max_position_limit
    {52, 4, true, E, 0, 0, 4095, false},                 // min_position_limit
    {63, 1, true, E, 52, 0, 255, false},                 // shutdown
    {64, 1, true, R, 0, 0, 1, false},                    // torque_enable
    {65, 1, true, R, 0, 0, 1, false},                    // led
    {68, 1, true, R, 2, 0, 2, false},                    // status_return_level
    {69, 1, false, R, 0, 0, 1, false},                   // registered_instruction
    {70, 1, false, R, 0, 0, 255, false},                 // hardware_error_status
    {76, 2, true, R, 1920, 0, 16383, false},             // velocity_i_gain
    {78, 2, true, R, 100, 0, 16383, false},              // velocity_p_gain
    {80, 2, true, R, 0, 0, 16383, false},                // position_d_gain
    {82, 2, true, R, 0, 0, 16383, false},                // position_i_gain
    {84, 2, true, R, 900, 0, 16383, false},              // position_p_gain
    {88, 2, true, R, 0, 0, 16383, false},                // feedforward_2nd_gain
    {90, 2, true, R, 0, 0, 16383, false},                // feedforward_1st_gain
    {98, 1, true, R, 0, 0, 127, false},                  // bus_watchdog
    {100, 2, true, R, 0, -885, 885, true},               // goal_pwm
    {102, 2, true, R, 0, -32768, 32767, true},           // goal_current (within +-Current Limit, checked apart)
    {104, 4, true, R, 0, -360, 360, true},               // goal_velocity
    {108, 4, true, R, 0, 0, 32767, false},               // profile_acceleration
    {112, 4, true, R, 0, 0, 32767, false},               // profile_velocity
    {116, 4, true, R, 0, 0, 4095, false},                // goal_position
    {120, 2, false, R, 0, 0, 32767, false},              // realtime_tick
    {122, 1, false, R, 0, 0, 1, false},                  // moving
    {123, 1, false, R, 0, 0, 255, false},                // moving_status
    {124, 2, false, R, 0, -885, 885, true},              // present_pwm
    {126, 2, false, R, 0, -32768, 32767, true},          // present_current
    {128, 4, false, R, 0, -kBig - 1, kBig, true},        // present_velocity
    {132, 4, false, R, 0, -kBig - 1, kBig, true},        // present_position
    {136, 4, false, R, 0, -kBig - 1, kBig, true},        // velocity_trajectory
    {140, 4, false, R, 0, -kBig - 1, kBig, true},        // position_trajectory
    {144, 2, false, R, 120, 0, 65535, false},            // present_input_voltage
    {146, 1, false, R, 30, 0, 255, false},               // present_temperature
};
constexpr int kItemCount = int(sizeof kItems / sizeof kItems[0]);
constexpr int kId = 7, kBaud = 8, kReturnDelay = 9, kOperatingMode = 11, kTorque = 64, kStatusLevel = 68,
              kRegistered = 69, kHwError = 70, kCurrentLimit = 38, kGoalCurrent = 102, kTick = 120,
              kPresentCurrent = 126, kPresentVelocity = 128, kPresentPosition = 132, kVoltage = 144,
              kTemperature = 146;
constexpr int kGoalCurrentItem = 36, kTorqueItem = 22;  // indices into kItems

// which item owns each table byte (-1: none); the indirect blocks are plain RAM bytes
struct OwnerMap {
    int8_t idx[kTableSize];
    constexpr OwnerMap() : idx{}
    {
        for (int a = 0; a < kTableSize; ++a) idx[a] = -1;
        for (int k = 0; k < kItemCount; ++k)
            for (int a = kItems[k].addr; a < kItems[k].addr + kItems[k].size; ++a) idx[a] = int8_t(k);
    }
};
constexpr OwnerMap kOwner{};
static_assert(kItems[kGoalCurrentItem].addr == kGoalCurrent && kItems[kTorqueItem].addr == kTorque,
              "item indices out of step with the table");

inline bool indirect(int a) { return (a >= 168 && a < 252) || (a >= 578 && a < 662); }

int64_t decode(const uint8_t *p, int size, bool is_signed)
{
    uint64_t u = 0;
    for (int i = 0; i < size; ++i) u |= uint64_t(p[i]) << (8 * i);
    if (is_signed && (u >> (8 * size - 1)) & 1u) return int64_t(u) - (int64_t(1) << (8 * size));
    return int64_t(u);
}
inline void put_le(uint8_t *t, int addr, int size, int64_t v)
{
    const uint64_t u = uint64_t(v);
    for (int i = 0; i < size; ++i) t[addr + i] = uint8_t(u >> (8 * i));
}


}  // namespace ah::sim::xh430
