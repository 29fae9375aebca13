"""The ground-station telemetry (GLOBAL_POSITION_INT, ATTITUDE, EXTENDED_SYS_STATE,
VFR_HUD, BATTERY_STATUS, MISSION_CURRENT) over the 9,600-baud radio model of the
SITL binary: each arrives at its rate, the line never overflows and the total stays
within the radio's share of the line. Real time, 12 s."""
from __future__ import annotations

import json
import time

from sitl_link import Station, sitl


def test_gcs_streams_fit_the_9600_baud_radio(make_target, tmp_path):
    make_target("sitl")
    stats = tmp_path / "stats.json"
    with sitl(duration=12, link="radio", extra=("--baud", "9600", "--stats", str(stats))) as port:
        gs = Station(port)
        gs.m.mav.set_gps_global_origin_send(1, 473977418, 85455939, 488000)
        t0, seen = time.time(), {}
        while time.time() - t0 < 8:
            m = gs.m.recv_match(blocking=True, timeout=0.5)
            if m is not None:
                seen[m.get_type()] = seen.get(m.get_type(), 0) + 1
        gs.close()
        end = time.time() + 15
        while not stats.exists() and time.time() < end:
            time.sleep(0.2)
    for kind, n in (("GLOBAL_POSITION_INT", 5), ("ATTITUDE", 6), ("EXTENDED_SYS_STATE", 6), ("VFR_HUD", 6),
                    ("BATTERY_STATUS", 1), ("MISSION_CURRENT", 6), ("HEARTBEAT", 6)):
        assert seen.get(kind, 0) >= n, (kind, seen)
    link = json.loads(stats.read_text())["links"][0]
    assert link["kind"] == "radio" and link["uart_overflows"] == 0 and link["tx_overflows"] == 0
    print(f"radio utilisation {link['utilisation']:.3f} of 9600 baud, budget {link['budget_bytes_per_s']} B/s")
    assert link["utilisation"] <= 0.86 + 1e-3
