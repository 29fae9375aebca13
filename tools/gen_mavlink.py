"""Generate the MAVLink 2 C headers (and the Python dialect module) at build time.

usage: python tools/gen_mavlink.py OUTDIR
The project dialect firmware/mavlink/aerohook.xml includes common.xml; mavgen
resolves includes next to the XML, so the message definitions that ship inside
the pymavlink wheel (pymavlink/dialects/v20/*.xml) are copied beside a copy of the
dialect first. Output: OUTDIR/c/aerohook/*.h (+ common, standard, minimal, the
protocol headers) and OUTDIR/python/aerohook.py. Nothing generated is committed.
"""
from __future__ import annotations

import pathlib
import shutil
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIALECT = ROOT / "firmware" / "mavlink" / "aerohook.xml"


def generate(outdir: pathlib.Path) -> None:
    import pymavlink
    from pymavlink.generator import mavgen

    xml_src = pathlib.Path(pymavlink.__file__).parent / "dialects" / "v20"
    xml_dir = outdir / "xml"
    xml_dir.mkdir(parents=True, exist_ok=True)
    for name in ("development.xml", "common.xml", "standard.xml", "minimal.xml"):
        shutil.copy(xml_src / name, xml_dir / name)
    shutil.copy(DIALECT, xml_dir / DIALECT.name)
    (outdir / "python").mkdir(parents=True, exist_ok=True)
    for lang, out in (("C", outdir / "c"), ("Python3", outdir / "python" / "aerohook.py")):
        opts = mavgen.Opts(str(out), wire_protocol="2.0", language=lang, validate=True)
        if not mavgen.mavgen(opts, [str(xml_dir / DIALECT.name)]):
            raise SystemExit(f"mavgen failed for {lang}")


def main(argv: list[str]) -> int:
    outdir = pathlib.Path(argv[1] if len(argv) > 1 else "build/mavlink")
    generate(outdir)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
