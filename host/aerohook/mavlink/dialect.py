"""The aerohook MAVLink 2 dialect for pymavlink (firmware/mavlink/aerohook.xml + common.xml).

``load()`` returns the mavgen-generated Python module (the installed package's
``aerohook/mavlink/generated/aerohook.py``, built into the wheel; in a checkout
``build/mavlink/python/aerohook.py`` from ``make mavlink``, generated on demand into a
cache folder when missing) and
registers it as ``pymavlink.dialects.v20.aerohook`` so that pymavlink's
``mavutil.mavlink_connection(..., dialect="aerohook")`` finds it. ``connect()`` opens
such a connection. The firmware's C headers come from the same XML, so both sides
agree on ids, layouts and CRC_EXTRA.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import sys
import tempfile
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = ["DIALECT", "xml_path", "load", "connect"]

DIALECT = "aerohook"
_MODNAME = f"pymavlink.dialects.v20.{DIALECT}"
_ENV_CACHE = "AEROHOOK_CACHE"


_PACKAGED = Path(__file__).resolve().parent / "generated"


def xml_path() -> Path:
    """The dialect XML: the installed package's copy, else the checkout's
    firmware/mavlink/aerohook.xml."""
    packaged = _PACKAGED / f"{DIALECT}.xml"
    if packaged.is_file():
        return packaged
    here = Path(__file__).resolve()
    for root in [*here.parents, Path.cwd()]:
        cand = root / "firmware" / "mavlink" / "aerohook.xml"
        if cand.is_file():
            return cand
    raise FileNotFoundError("firmware/mavlink/aerohook.xml was not found (install the aerohook wheel or run from "
                            "the aerohook checkout)")


def _built_module(xml: Path) -> Path | None:
    """The packaged module next to the packaged XML, or the checkout's
    build/mavlink/python/aerohook.py, if it exists and is newer than the XML."""
    if xml.parent == _PACKAGED:
        cand = _PACKAGED / f"{DIALECT}.py"
        return cand if cand.is_file() else None
    cand = xml.parent.parent.parent / "build" / "mavlink" / "python" / f"{DIALECT}.py"
    if cand.is_file() and cand.stat().st_mtime >= xml.stat().st_mtime:
        return cand
    return None


def _generate(xml: Path) -> Path:
    """Run mavgen for the XML into a cache folder keyed by the XML's hash."""
    import pymavlink
    from pymavlink.generator import mavgen

    digest = hashlib.sha256(xml.read_bytes()).hexdigest()[:16]
    base = Path(os.environ.get(_ENV_CACHE) or Path(tempfile.gettempdir()) / "aerohook-cache")
    out = base / f"mavlink-{digest}"
    target = out / f"{DIALECT}.py"
    if target.is_file():
        return target
    xml_dir = out / "xml"
    xml_dir.mkdir(parents=True, exist_ok=True)
    src = Path(pymavlink.__file__).parent / "dialects" / "v20"
    for name in ("development.xml", "common.xml", "standard.xml", "minimal.xml"):
        shutil.copy(src / name, xml_dir / name)
    shutil.copy(xml, xml_dir / xml.name)
    tmp = out / f".{DIALECT}.{os.getpid()}.py"
    opts = mavgen.Opts(str(tmp), wire_protocol="2.0", language="Python3", validate=True)
    if not mavgen.mavgen(opts, [str(xml_dir / xml.name)]):
        raise RuntimeError(f"mavgen failed for {xml}")
    os.replace(tmp, target)  # atomic: concurrent callers never import a half-written module
    return target


def load() -> ModuleType:
    """The generated dialect module, importable as pymavlink.dialects.v20.aerohook."""
    mod = sys.modules.get(_MODNAME)
    if mod is not None:
        return mod
    import pymavlink.dialects.v20 as v20

    xml = xml_path()
    path = _built_module(xml) or _generate(xml)
    spec = importlib.util.spec_from_file_location(_MODNAME, path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[_MODNAME] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[_MODNAME]
        raise
    setattr(v20, DIALECT, mod)
    return mod


def connect(device: str, **kwargs: Any):
    """``mavutil.mavlink_connection(device, dialect="aerohook", ...)`` on MAVLink 2.

    pymavlink picks the v1.0 or v2.0 dialect folder from the MAVLINK20 environment
    variable at connection time; it is set here because this dialect exists only for
    MAVLink 2.
    """
    os.environ["MAVLINK20"] = "1"
    load()
    from pymavlink import mavutil

    return mavutil.mavlink_connection(device, dialect=DIALECT, **kwargs)
