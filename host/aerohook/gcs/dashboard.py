"""The ground station's terminal dashboard: one screen of text from a Telemetry."""
from __future__ import annotations

import numpy as np

from .modes import AH_MODES
from .telemetry import Telemetry

__all__ = ["render"]


def _f(x: float, fmt: str = "{:7.2f}") -> str:
    return "    --- " if not np.isfinite(x) else fmt.format(x)


def _vec(v, fmt: str = "{:7.2f}") -> str:
    return " ".join(_f(float(x), fmt) for x in np.asarray(v, dtype=float))


def render(t: Telemetry, now: float, title: str = "aerohook ground station") -> str:
    """The dashboard as text (no ANSI codes, so tests and logs can read it)."""
    hb = t.heartbeat_age(now)
    link = "CONNECTED" if t.connected(now) else ("NO HEARTBEAT" if t.last_heartbeat is None else "LINK LOST")
    lines = [
        f"{title} — {link}  (heartbeat {hb:5.1f} s ago)" if np.isfinite(hb) else f"{title} — {link}",
        f"armed: {'YES' if t.armed else 'no '}   mode: {AH_MODES.get(t.mode, t.mode)}   battery: {_f(t.battery_v, '{:5.2f}')} V"
        f" ({t.battery_remaining if t.battery_remaining >= 0 else '--'} %)",
        "",
        f"attitude  roll/pitch/yaw [deg] {_vec(np.degrees(t.attitude_rpy))}",
        f"rates     body FLU [rad/s]     {_vec(t.rates_B)}",
        f"position  ENU [m]              {_vec(t.position_W)}",
        f"velocity  ENU [m/s]            {_vec(t.velocity_W)}",
        f"joints    theta [deg]          {_vec(np.degrees(t.joints))}   target {_vec(np.degrees(t.joint_targets))}",
        f"          theta_dot [rad/s]    {_vec(t.joint_rates)}",
        f"motors    ESC pulse [us]       {_vec(t.motors_us, '{:7.0f}')}",
    ]
    if t.estimator:
        e = t.estimator
        lines.append(f"estimator pos std [m] {_vec(e['pos_std'], '{:6.3f}')}   att std [deg] "
                     f"{_vec(np.degrees(e['att_std']), '{:6.2f}')}   innovation ratio {e['innovation_ratio']:5.2f}"
                     f"   flags 0x{e['flags']:04x}   failsafe 0x{e['failsafe']:02x}")
    else:
        lines.append("estimator --- (no AH_ESTIMATOR_HEALTH yet)")
    lines.append("")
    lines.append(f"link: {t.link.received} received, {t.link.lost} lost ({100 * t.link.loss_ratio:4.1f} % loss)")
    rates = t.rates(now)
    if rates:
        lines.append("rates [Hz]: " + "  ".join(f"{k} {v:5.1f}" for k, v in sorted(rates.items())))
    for s in t.statustext:
        lines.append(f"> {s}")
    return "\n".join(lines)
