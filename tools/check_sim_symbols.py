#!/usr/bin/env python3
"""Check that no simulation code of shared_c reached a firmware image.

shared_c/src/sim (plant, world, contact, sensor models, rng) is for the host only;
the firmware links shared_c/src/flight. This lists the global symbols the sim
objects define (`nm --defined-only -g`) and fails if any of them is defined in the
image as well:

    tools/check_sim_symbols.py --nm arm-none-eabi-nm build/teensy/firmware.elf SIM.o...

Exit 0: none linked. Exit 1: the symbols found, one a line. Exit 2: bad input (a
missing file, nm failing, or sim objects that define nothing, which would make the
check vacuous).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path


def defined_globals(nm: str, path: Path) -> set[str]:
    """Global symbols defined in an object or image (code, data, bss, read-only)."""
    out = subprocess.run([nm, "--defined-only", "-g", str(path)], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"{nm} {path}: {out.stderr.strip() or 'failed'}")
    syms = set()
    for line in out.stdout.splitlines():
        parts = line.split()
        # "ADDRESS TYPE NAME"; object headers ("file.o:") and blank lines have fewer
        if len(parts) == 3 and parts[1] in "TDBRVWSGtdbr":
            syms.add(parts[2])
    return syms


def sim_symbols_in_image(nm: str, image: Path, sim_objects: list[Path]) -> dict[str, list[str]]:
    """{symbol: [sim objects defining it]} for every sim symbol the image defines."""
    image_syms = defined_globals(nm, image)
    found: dict[str, list[str]] = {}
    total = 0
    for obj in sim_objects:
        syms = defined_globals(nm, obj)
        total += len(syms)
        for s in sorted(syms & image_syms):
            found.setdefault(s, []).append(obj.name)
    if total == 0:
        raise RuntimeError("the sim objects define no global symbol: nothing to check against")
    return found


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nm", default="nm", help="the nm of the image's toolchain")
    ap.add_argument("image", type=Path)
    ap.add_argument("sim_objects", type=Path, nargs="+")
    args = ap.parse_args(argv)
    for p in [args.image, *args.sim_objects]:
        if not p.is_file():
            print(f"check_sim_symbols: {p}: no such file", file=sys.stderr)
            return 2
    try:
        found = sim_symbols_in_image(args.nm, args.image, args.sim_objects)
    except (RuntimeError, OSError) as exc:
        print(f"check_sim_symbols: {exc}", file=sys.stderr)
        return 2
    if found:
        print(f"{args.image}: {len(found)} simulation symbol(s) linked into the firmware:")
        for s, objs in sorted(found.items()):
            print(f"  {s}  (from {', '.join(objs)})")
        return 1
    print(f"{args.image}: no symbol of the {len(args.sim_objects)} shared_c/src/sim objects is linked")
    return 0


if __name__ == "__main__":
    sys.exit(main())
