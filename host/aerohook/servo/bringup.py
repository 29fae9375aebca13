"""Give one servo the ID and bus rate the firmware uses, then prove it by reading back.

Dynamixel Wizard's way: one servo at a time. The servo to change is found by a scan
(any standard rate); the set-up refuses, before writing anything, when it is not
exactly one XH430, when two servos share its ID (their replies collide), or when the
target ID at the target rate is already taken by another servo on the line.

Write order (EEPROM items need Torque Enable = 0, XH430 e-manual): torque off, ID
(the status packet may come from the old or the new ID), Baud Rate (answered at the old
rate, the new rate applies after the status packet), then at the new rate: PING the new
ID, READ ID and Baud Rate back."""
from __future__ import annotations

from dataclasses import dataclass, field

from .client import (ADDR_BAUD, ADDR_ID, ADDR_MODEL, ADDR_TORQUE_ENABLE, BAUD_BY_CODE, CODE_BY_BAUD, MODEL_XH430_W210,
                     Collision, DxlClient, NoReply)
from .scan import Found, ScanResult


class SetupRefused(Exception):
    """Nothing was written: the line is not in a state to set up one servo (user error)."""


class SetupFailed(Exception):
    """A write or the read-back failed part way; the message says what the servo holds now."""


def firmware_settings() -> tuple[tuple[int, ...], int]:
    """The servo IDs (joint 1, joint 2) and bus rate the firmware uses (params.toml [servo])."""
    from .. import params  # numpy: only when asked

    s = params.default()["servo"]
    return tuple(int(i) for i in s["ids"]), int(s["bus_baud"])


@dataclass
class SetupReport:
    before: Found
    dxl_id: int
    baud: int
    steps: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        return {"from": {"id": self.before.dxl_id, "baud": self.before.baud}, "id": self.dxl_id, "baud": self.baud,
                "steps": self.steps, "verified": True}


def choose(scan: ScanResult, from_id: int | None, from_baud: int | None, new_id: int, new_baud: int) -> Found:
    """The one servo to set up, or SetupRefused saying why (nothing written yet)."""
    cands = [f for f in scan.found if (from_id is None or f.dxl_id == from_id)
             and (from_baud is None or f.baud == from_baud)]
    where = " ".join(x for x in (f"ID {from_id}" if from_id is not None else "",
                                 f"at {from_baud} bps" if from_baud is not None else "") if x)
    if not scan.found:
        raise SetupRefused("no servo answers on any rate scanned: check power (the XH430 needs 12 V) and wiring")
    if not cands:
        raise SetupRefused(f"no servo answers {where}; found: " + "; ".join(f.describe() for f in scan.found))
    if len(cands) > 1:
        raise SetupRefused(f"{len(cands)} servos answer ({'; '.join(f.describe() for f in cands)}): connect only the "
                           "one to set up, or pick it with --from-id / --from-baud")
    f = cands[0]
    if f.collision:
        raise SetupRefused(f"more than one servo answers at ID {f.dxl_id} at {f.baud} bps (their replies collide): "
                           "connect one servo at a time")
    if f.model != MODEL_XH430_W210:
        raise SetupRefused(f"ID {f.dxl_id} at {f.baud} bps is {f.model_name}"
                           + (f" ({f.error})" if f.error else "")
                           + f": the firmware drives the XH430-W210 (model {MODEL_XH430_W210}) only")
    for other in scan.found:
        if other is not f and other.dxl_id == new_id and other.baud == new_baud:
            raise SetupRefused(f"ID {new_id} at {new_baud} bps is already taken by another servo: "
                               "disconnect it or choose another --id")
    return f


def setup_servo(client: DxlClient, f: Found, new_id: int, new_baud: int) -> SetupReport:
    if not 0 <= new_id <= 252:
        raise SetupRefused(f"--id must be 0..252, got {new_id}")
    if new_baud not in CODE_BY_BAUD:
        raise SetupRefused(f"--baud must be one of {sorted(CODE_BY_BAUD)}, got {new_baud}")
    rep = SetupReport(f, new_id, new_baud)
    t = client.t
    t.set_baud(f.baud)
    dxl_id = f.dxl_id

    def write(addr: int, value: int, what: str, accept: set[int] | None = None, retries: int = 0) -> None:
        try:
            st = client.write(dxl_id, addr, bytes([value]), accept, retries)
        except (NoReply, Collision) as exc:
            # a lost status packet does not say whether the write took: look before saying
            raise SetupFailed(f"{what}: {exc}; {_whereabouts(client, f, dxl_id, new_id, new_baud)}") from None
        if st.error & 0x7F:
            raise SetupFailed(f"{what}: servo answered {st.error_text}; it holds ID {dxl_id} at {t.baud} bps")
        rep.steps.append(what)

    write(ADDR_TORQUE_ENABLE, 0, "torque off", retries=1)  # idempotent: safe to repeat
    if new_id != dxl_id:
        write(ADDR_ID, new_id, f"ID {dxl_id} -> {new_id}", {dxl_id, new_id})
        dxl_id = new_id
    if new_baud != f.baud:
        write(ADDR_BAUD, CODE_BY_BAUD[new_baud], f"baud {f.baud} -> {new_baud}")
        t.set_baud(new_baud)
    # read-back at the new rate and ID
    try:
        st = client.read(dxl_id, ADDR_MODEL, 2)
        model = st.params[0] | st.params[1] << 8
        st = client.read(dxl_id, ADDR_ID, 2)
    except (NoReply, Collision) as exc:
        raise SetupFailed(f"read-back at ID {dxl_id}, {new_baud} bps failed ({exc}): rescan with "
                          "`aerohook servo scan` to see where the servo is") from None
    got_id, got_code = st.params[0], st.params[1]
    if (got_id, BAUD_BY_CODE.get(got_code), model) != (new_id, new_baud, f.model):
        raise SetupFailed(f"read-back gave ID {got_id}, baud code {got_code}, model {model}; "
                          f"expected ID {new_id}, code {CODE_BY_BAUD[new_baud]}, model {f.model}")
    rep.steps.append(f"read back ID {got_id}, baud code {got_code} ({new_baud} bps)")
    return rep


def _whereabouts(client: DxlClient, f: Found, dxl_id: int, new_id: int, new_baud: int) -> str:
    """Where the servo answers now, among the IDs and rates it could hold."""
    t = client.t
    for baud in dict.fromkeys((t.baud, f.baud, new_baud)):
        t.set_baud(baud)
        for i in dict.fromkeys((dxl_id, new_id, f.dxl_id)):
            try:
                client.ping(i)
            except (NoReply, Collision):
                continue
            return f"the servo now answers as ID {i} at {baud} bps"
    return "the servo no longer answers: rescan with `aerohook servo scan`"
