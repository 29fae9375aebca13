"""``aerohook hil``: the simulated world against a real (or SITL) firmware over USB serial.

PX4-style lockstep (aerohook.sim.hil): each step sends HIL_SENSOR + AH_HIL_JOINT_SENSOR
and waits for the HIL_ACTUATOR_CONTROLS with the same time_usec before the world moves
on, so the simulator owns the clock. Sets HIL_ENABLE = 1 on the vehicle first.
Writes DIR/hil.tlog (both directions) and DIR/hil_summary.json (round-trip latency
median / p99, missed steps, steps/s).

Against the SITL: ``build/sitl/aerohook_sitl --serial /dev/pts/N`` (the slave of a pty
pair, e.g. from ``socat -d -d pty,raw,echo=0 pty,raw,echo=0``) and
``aerohook hil --port`` the other end.
"""
from __future__ import annotations

import argparse
from pathlib import Path



def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("hil", help="hardware in the loop: the simulated plant against the firmware over serial")
    p.add_argument("--port", required=True,
                   help="serial device (/dev/ttyACM0) or pyserial URL (socket://HOST:PORT)")
    p.add_argument("--baud", type=int, default=921600, help="baud rate (default 921600; USB CDC ignores it)")
    p.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    p.add_argument("--rate", type=float, default=1000.0, help="lockstep rate [Hz] (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise and the world (default 0)")
    p.add_argument("--arm-at", type=float, default=None, metavar="S",
                   help="send COMPONENT_ARM_DISARM (arm) at this simulated time")
    p.add_argument("--step-timeout", type=float, default=0.25,
                   help="seconds to wait for one step's answer before counting it missed (default 0.25)")
    p.add_argument("--out", type=Path, default=Path("out/hil"), help="output folder (hil.tlog, hil_summary.json)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..sim.hil import HilBridge, HilConfig, HilError, HilLinkLost

    if not args.duration > 0:
        raise SystemExit("aerohook hil: --duration must be > 0 seconds")
    if not args.rate > 0:
        raise SystemExit("aerohook hil: --rate must be > 0 Hz")
    cfg = HilConfig(port=args.port, baud=args.baud, rate_hz=args.rate, duration_s=args.duration, seed=args.seed,
                    step_timeout_s=args.step_timeout, out=args.out)
    try:
        bridge = HilBridge(cfg)
    except (HilError, ValueError) as exc:
        raise SystemExit(f"aerohook hil: {exc}") from None
    arm_step = None if args.arm_at is None else int(round(args.arm_at * args.rate))

    def on_step(b: HilBridge, k: int) -> None:
        if k == arm_step:
            b.arm()

    bar = None
    progress = None
    if not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(total=int(round(args.duration * args.rate)), unit="step", desc="hil", mininterval=0.5,
                   leave=False)
        progress = lambda done, n: bar.update(1)  # noqa: E731
    code = 0
    try:
        bridge.connect()
        s = bridge.run(on_step=on_step, progress=progress)
    except HilLinkLost as exc:
        s = bridge.summary()
        print(f"aerohook hil: {exc}")
        code = 1
    except HilError as exc:
        bridge.close()
        raise SystemExit(f"aerohook hil: {exc}") from None
    finally:
        if bar is not None:
            bar.close()
    bridge.close()
    rtt = s["rtt_ms"]
    lat = "n/a" if rtt["median"] is None else f"median {rtt['median']:.3f} ms, p99 {rtt['p99']:.3f} ms"
    print(f"aerohook hil: {s['steps']} steps at {args.rate:g} Hz in {s['wall_s']:.2f} s wall "
          f"({s['steps_per_s']:.0f} steps/s, {s['realtime_factor']:.2f}x realtime); "
          f"missed {s['missed_steps']}, late {s['late_replies']}; round trip {lat}")
    print(f"  {args.out / 'hil.tlog'}, {args.out / 'hil_summary.json'}")
    return code
