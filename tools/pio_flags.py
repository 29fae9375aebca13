"""PlatformIO post script for [env:teensy40]: the flags of mk/teensy_flags.txt.

`make teensy` and PlatformIO read the same file, so both compile the same sources
with the same flags: this script takes away what PlatformIO's teensy platform adds
that the project must not have (the `pio_unflags` group: -fsingle-precision-constant
would turn every double literal into a float, an older C++ dialect, -O2), and adds
the project's groups: `opt` to every unit, and `own_defines`, `own_warn`, `own_c`,
`own_cxx` to the project's own sources only (PlatformIO's "projenv"), so the Teensy
core and its libraries never meet -Werror. The core's defines and CPU flags come
from PlatformIO's board file for the teensy40, as the core's Makefile sets them.
"""
from __future__ import annotations

import os
import shlex

FLAGS_FILE = os.path.join("mk", "teensy_flags.txt")


def read_groups(path: str) -> dict[str, list[str]]:
    """`name: flags` lines of teensy_flags.txt (comments and blank lines skipped)."""
    groups: dict[str, list[str]] = {}
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            line = line.strip()
            if not line or line.startswith("#") or ":" not in line:
                continue
            name, flags = line.split(":", 1)
            groups[name.strip()] = shlex.split(flags)
    return groups


def split_defines(flags: list[str]) -> list:
    """-DNAME=VALUE flags as SCons CPPDEFINES entries."""
    out: list = []
    for f in flags:
        body = f[2:]
        out.append(tuple(body.split("=", 1)) if "=" in body else body)
    return out


def apply(env, projenv, root: str) -> None:
    g = read_groups(os.path.join(root, FLAGS_FILE))
    for e in (env, projenv):
        e.ProcessUnFlags(g["pio_unflags"])
        e.Append(CCFLAGS=g["opt"])
    # the core's dialect (its Makefile's), in place of the platform's older one
    env.Append(CXXFLAGS=[f for f in g["core_cxx"] if f.startswith("-std=")])
    projenv.Append(CPPDEFINES=split_defines(g["own_defines"]), CCFLAGS=g["own_warn"], CFLAGS=g["own_c"],
                   CXXFLAGS=g["own_cxx"])


try:
    Import("env", "projenv")  # type: ignore[name-defined]  # noqa: F821  (SCons builtin)
except NameError:  # imported by a test, not run by PlatformIO
    pass
else:
    apply(env, projenv, env["PROJECT_DIR"])  # type: ignore[name-defined]  # noqa: F821
