"""The XH430-W210 control table (ROBOTIS e-manual, XH430-W210 control table: EEPROM and RAM
areas, sizes, access, defaults and ranges) and its units, for the code that reads the C++
servo model's table (fast_xh430.py) and the tests that check it."""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass

__all__ = ["Item", "ITEMS", "CODEC", "TABLE_SIZE", "MODEL_NUMBER", "AMP_PER_UNIT", "RAD_PER_COUNT",
           "RAD_S_PER_UNIT", "BAUD_BY_CODE"]

MODEL_NUMBER = 1010
AMP_PER_UNIT = 2.69e-3
RAD_PER_COUNT = 2.0 * math.pi / 4096.0
RAD_S_PER_UNIT = 0.229 * 2.0 * math.pi / 60.0

TABLE_SIZE = 662  # through the indirect data block at 578-661


@dataclass(frozen=True)
class Item:
    addr: int
    size: int
    name: str
    writable: bool
    eeprom: bool
    default: int
    lo: int
    hi: int
    signed: bool = False


def _items() -> list[Item]:
    E, R = True, False
    big = 2**31 - 1
    return [
        Item(0, 2, "model_number", False, E, MODEL_NUMBER, 0, 65535),
        Item(2, 4, "model_information", False, E, 0, 0, 2**32 - 1),
        Item(6, 1, "firmware_version", False, E, 48, 0, 255),
        Item(7, 1, "id", True, E, 1, 0, 252),
        Item(8, 1, "baud_rate", True, E, 1, 0, 7),
        Item(9, 1, "return_delay_time", True, E, 250, 0, 254),
        Item(10, 1, "drive_mode", True, E, 0, 0, 13),
        Item(11, 1, "operating_mode", True, E, 3, 0, 16),
        Item(12, 1, "secondary_id", True, E, 255, 0, 255),
        Item(13, 1, "protocol_type", True, E, 2, 1, 2),
        Item(20, 4, "homing_offset", True, E, 0, -1044479, 1044479, True),
        Item(24, 4, "moving_threshold", True, E, 10, 0, 1023),
        Item(31, 1, "temperature_limit", True, E, 80, 0, 100),
        Item(32, 2, "max_voltage_limit", True, E, 160, 95, 160),
        Item(34, 2, "min_voltage_limit", True, E, 95, 95, 160),
        Item(36, 2, "pwm_limit", True, E, 885, 0, 885),
        Item(38, 2, "current_limit", True, E, 648, 0, 648),
        Item(40, 4, "acceleration_limit", True, E, 32767, 0, 32767),
        Item(44, 4, "velocity_limit", True, E, 360, 0, 1023),
        Item(48, 4, "max_position_limit", True, E, 4095, 0, 4095),
        Item(52, 4, "min_position_limit", True, E, 0, 0, 4095),
        Item(63, 1, "shutdown", True, E, 52, 0, 255),
        Item(64, 1, "torque_enable", True, R, 0, 0, 1),
        Item(65, 1, "led", True, R, 0, 0, 1),
        Item(68, 1, "status_return_level", True, R, 2, 0, 2),
        Item(69, 1, "registered_instruction", False, R, 0, 0, 1),
        Item(70, 1, "hardware_error_status", False, R, 0, 0, 255),
        Item(76, 2, "velocity_i_gain", True, R, 1920, 0, 16383),
        Item(78, 2, "velocity_p_gain", True, R, 100, 0, 16383),
        Item(80, 2, "position_d_gain", True, R, 0, 0, 16383),
        Item(82, 2, "position_i_gain", True, R, 0, 0, 16383),
        Item(84, 2, "position_p_gain", True, R, 900, 0, 16383),
        Item(88, 2, "feedforward_2nd_gain", True, R, 0, 0, 16383),
        Item(90, 2, "feedforward_1st_gain", True, R, 0, 0, 16383),
        Item(98, 1, "bus_watchdog", True, R, 0, 0, 127),
        Item(100, 2, "goal_pwm", True, R, 0, -885, 885, True),
        Item(102, 2, "goal_current", True, R, 0, -32768, 32767, True),  # within +-Current Limit, checked apart
        Item(104, 4, "goal_velocity", True, R, 0, -360, 360, True),
        Item(108, 4, "profile_acceleration", True, R, 0, 0, 32767),
        Item(112, 4, "profile_velocity", True, R, 0, 0, 32767),
        Item(116, 4, "goal_position", True, R, 0, 0, 4095),
        Item(120, 2, "realtime_tick", False, R, 0, 0, 32767),
        Item(122, 1, "moving", False, R, 0, 0, 1),
        Item(123, 1, "moving_status", False, R, 0, 0, 255),
        Item(124, 2, "present_pwm", False, R, 0, -885, 885, True),
        Item(126, 2, "present_current", False, R, 0, -32768, 32767, True),
        Item(128, 4, "present_velocity", False, R, 0, -big - 1, big, True),
        Item(132, 4, "present_position", False, R, 0, -big - 1, big, True),
        Item(136, 4, "velocity_trajectory", False, R, 0, -big - 1, big, True),
        Item(140, 4, "position_trajectory", False, R, 0, -big - 1, big, True),
        Item(144, 2, "present_input_voltage", False, R, 120, 0, 65535),
        Item(146, 1, "present_temperature", False, R, 30, 0, 255),
    ]


ITEMS = {it.name: it for it in _items()}
# little-endian packers by item, for the hot paths (present values every cycle, goal current every step)
CODEC = {it.name: (struct.Struct("<" + {1: "b", 2: "h", 4: "i"}[it.size] if it.signed
                                  else "<" + {1: "B", 2: "H", 4: "I"}[it.size]), it.addr) for it in ITEMS.values()}

#: Baud Rate (8) codes of the X series (ROBOTIS e-manual, control table, Baud Rate)
BAUD_BY_CODE = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000,
                7: 4_500_000}
