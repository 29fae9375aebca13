"""This vehicle's flight modes as they appear in HEARTBEAT / CURRENT_MODE custom_mode.

The firmware numbers its modes internally as ArduCopter does (AH_MODE in
aerohook.xml) and sends each link either that number or PX4's custom-mode word
(main mode in bits 16-23, sub mode in bits 24-31), see docs/gcs.md "Flight modes"
and the GCS_MODE_MAP parameter. ``ah_mode`` reads both back.
"""
from __future__ import annotations

__all__ = ["AH_MODES", "PX4_WORD", "ah_mode", "mode_name"]

# AH_MODE (= ArduCopter number) -> our name
AH_MODES = {0: "MANUAL", 3: "MISSION", 4: "OFFBOARD", 5: "HOLD", 6: "RTL", 9: "LAND"}
# AH_MODE -> PX4 (main, sub), as px4_custom_mode.h numbers them: STABILIZED, AUTO_LOITER,
# OFFBOARD, AUTO_MISSION, AUTO_RTL, AUTO_LAND
_PX4 = {0: (7, 0), 5: (4, 3), 4: (6, 0), 3: (4, 4), 6: (4, 5), 9: (4, 6)}
PX4_WORD = {mode: main << 16 | sub << 24 for mode, (main, sub) in _PX4.items()}
_FROM_PX4 = {word: mode for mode, word in PX4_WORD.items()}


def ah_mode(custom_mode: int) -> int | None:
    """AH_MODE of a custom_mode in either numbering, or None if it is none of ours."""
    c = int(custom_mode)
    if c >= 1 << 16:
        return _FROM_PX4.get(c & 0xFFFF0000)
    return c if c in AH_MODES else None


def mode_name(custom_mode: int) -> str:
    m = ah_mode(custom_mode)
    return AH_MODES[m] if m is not None else f"Mode({int(custom_mode)})"
