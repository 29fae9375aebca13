"""PlatformIO pre-build script: generate what `make gen` generates.

PlatformIO runs this with SCons' `env` in scope (Import("env")). It writes
build/mavlink/c (mavgen from firmware/mavlink/aerohook.xml, pymavlink taken from
PlatformIO's Python: `pio pkg exec -- pip install pymavlink` once) and
build/gen/vehicle_default.c from the single parameter file.
"""
import os
import subprocess
import sys

Import("env")  # type: ignore[name-defined]  # noqa: F821  (SCons builtin)

root = env["PROJECT_DIR"]  # type: ignore[name-defined]  # noqa: F821
py = sys.executable
subprocess.check_call([py, os.path.join(root, "tools", "gen_mavlink.py"), os.path.join(root, "build", "mavlink")])
subprocess.check_call([py, os.path.join(root, "tools", "gen_params_c.py"),
                       os.path.join(root, "host", "aerohook", "data", "params.toml"),
                       os.path.join(root, "build", "gen", "vehicle_default.c")])
# the MAVLink parameter table (firmware/src/mavlink/param_table.h) from the same file
subprocess.check_call([py, os.path.join(root, "tools", "gen_param_table.py"),
                       os.path.join(root, "host", "aerohook", "data", "params.toml"),
                       os.path.join(root, "build", "gen")])
