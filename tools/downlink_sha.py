#!/usr/bin/env python3
"""SHA-256 of every byte the firmware transmits, per link, over a default SITL flight
and a pick-and-place mission (both in compiled spans): the proof that a firmware
speed-up changed no behaviour. Run it before and after a change and compare.

    .venv/bin/python tools/downlink_sha.py [--flight-s 10] [--json OUT] [--against OLD.json]

--against exits 1 when any link's bytes differ from an earlier run's JSON.
"""
from __future__ import annotations

import argparse
import collections
import hashlib
import json
import sys
from pathlib import Path


def _flight(seconds: float) -> dict[int, bytearray]:
    from aerohook.sim.sitl import Sitl, SitlConfig
    from aerohook.sim.sitl_flight import FlightPlan, fly

    links: dict[int, bytearray] = collections.defaultdict(bytearray)
    sitl = Sitl(SitlConfig(seed=0), on_tx=lambda link, data, t_us: links[link].extend(data))
    fly(sitl, seconds, FlightPlan())
    return links


def _mission() -> tuple[dict[int, bytearray], bool]:
    from aerohook.sim.sitl import Sitl, SitlConfig
    from aerohook.sim.sitl_mission import GroundStation, MissionPlan, fly_mission

    links: dict[int, bytearray] = collections.defaultdict(bytearray)
    holder: list[GroundStation] = []

    def on_tx(link: int, data: bytes, t_us: int) -> None:
        links[link].extend(data)
        holder[0].on_tx(link, data, t_us)

    # as sitl_mission.run, but every link's bytes reach on_tx (no keep_frames filter)
    sitl = Sitl(SitlConfig(seed=0), on_tx=on_tx)
    holder.append(GroundStation(sitl))
    res = fly_mission(sitl, holder[0], MissionPlan())
    return links, bool(res["success"])


def _digest(links: dict[int, bytearray]) -> dict[str, dict[str, object]]:
    return {str(k): {"bytes": len(v), "sha256": hashlib.sha256(bytes(v)).hexdigest()}
            for k, v in sorted(links.items())}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flight-s", type=float, default=10.0)
    ap.add_argument("--json", type=Path, help="write the digests here")
    ap.add_argument("--against", type=Path, help="an earlier run's JSON: exit 1 on any difference")
    args = ap.parse_args(argv)
    mission, ok = _mission()
    out = {"flight": _digest(_flight(args.flight_s)), "mission": _digest(mission), "mission_success": ok}
    text = json.dumps(out, indent=1)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    if args.against:
        old = json.loads(args.against.read_text())
        same = old == out
        print("downlink: identical" if same else "downlink: DIFFERS", file=sys.stderr)
        return 0 if same else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
