"""Two simulations in one process: the firmware host library keeps everything of a
board (sim clock, I2C buses and faults, chip models, the FlightApp, its parameter
storage, the MAVLink parser state) in the instance the Sitl owns, so two Sitls stepped
in turn fly exactly as each does alone. The reference is each flight run alone in a
Sitl of its own with nothing else alive: a disturbance by
the other simulation (a shared clock, bus, chip or parser) changes the trajectory,
which is chaotic enough under noise that any shared state shows in the last bits."""
from __future__ import annotations

import gc

import numpy as np
import pytest

from aerohook.fw.sensors import Fault
from aerohook.sim.sitl import Sitl, SitlConfig

STEPS = 2500      # 2.5 s: arm at 1 s, climb
CHUNK = 50        # the two alternate every 50 ms


def _scenario(name: str):
    """(config, actions by step): two different flights."""
    if name == "a":  # climb to 0.6 m, seed 11
        return SitlConfig(seed=11), {1000: ("arm",), 1000 + 1: ("sp", (0.0, 0.0, 0.6))}
    # seed 23, the controller on the truth, a 0.3 m sideways target and an I2C fault on the LSM6DSOX
    return (SitlConfig(seed=23, state_source="truth", gyro_sigma=0.004),
            {900: ("arm",), 950: ("sp", (0.3, 0.0, 0.4)), 1500: ("fault", "lsm", int(Fault.VANISH))})


def _act(sitl: Sitl, action) -> None:
    if action[0] == "arm":
        sitl.arm(True)
    elif action[0] == "sp":
        sitl.set_setpoint(list(action[1]))
    else:
        sitl.inject_i2c_fault(action[1], action[2])


def _advance(sitl: Sitl, actions: dict, k0: int, k1: int) -> None:
    k = k0
    while k < k1:
        if k in actions:
            _act(sitl, actions[k])
        nxt = min([k1] + [a for a in actions if k < a < k1])
        sitl.run_steps(nxt - k)
        k = nxt


def _fingerprint(sitl: Sitl) -> dict:
    d = sitl.diag()
    return {"xi": sitl.truth.xi.copy(), "nu": sitl.truth.nu.copy(), "est_xi": d["xi"], "armed": d["armed"],
            "passes": d["passes"], "camera_updates": d["camera_updates"], "imu_samples": d["imu_samples"],
            "imu_source": d["imu_source"], "now_us": d["now_us"]}


def _solo(name: str) -> dict:
    cfg, actions = _scenario(name)
    s = Sitl(cfg)
    _advance(s, actions, 0, STEPS)
    fp = _fingerprint(s)
    del s
    gc.collect()
    return fp


def _same(a: dict, b: dict) -> None:
    for k in a:
        if isinstance(a[k], np.ndarray):
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        else:
            assert a[k] == b[k], k


@pytest.fixture(scope="module")
def solo() -> dict:
    return {n: _solo(n) for n in ("a", "b")}


def test_two_sitls_side_by_side_each_fly_as_alone(solo):
    (ca, acts_a), (cb, acts_b) = _scenario("a"), _scenario("b")
    a, b = Sitl(ca), Sitl(cb)
    for k in range(0, STEPS, CHUNK):
        _advance(a, acts_a, k, k + CHUNK)
        _advance(b, acts_b, k, k + CHUNK)
    fa, fb = _fingerprint(a), _fingerprint(b)
    _same(solo["a"], fa)
    _same(solo["b"], fb)
    # and the two flights really are different ones (the check above could not pass by accident)
    assert fa["armed"] and fb["armed"]
    assert abs(fa["xi"][1] - fb["xi"][1]) > 0.01 or abs(fa["xi"][0] - fb["xi"][0]) > 0.05
    assert fb["imu_source"] != fa["imu_source"]  # b lost its LSM6DSOX and failed over


def test_instances_have_their_own_clock_and_faults():
    a = Sitl(SitlConfig(seed=1))
    a0 = a.diag()["now_us"]  # after the boot's own bus traffic
    b = Sitl(SitlConfig(seed=2))
    b0 = b.diag()["now_us"]
    a.run_steps(30)
    b.run_steps(7)
    b.inject_i2c_fault("lsm", int(Fault.VANISH))
    assert a.diag()["now_us"] - a0 == 30_000
    assert b.diag()["now_us"] - b0 == 7_000
    a.run_steps(300)
    b.run_steps(300)
    # b lost its LSM6DSOX and failed over; a's is untouched by b's fault
    assert b.diag()["imu_failovers"] >= 1 and b.diag()["imu_source"] != a.diag()["imu_source"]
    assert a.diag()["imu_failovers"] == 0


def test_a_freed_instance_leaves_the_other_running():
    a = Sitl(SitlConfig(seed=5))
    b = Sitl(SitlConfig(seed=5))
    a.run_steps(200)
    b.run_steps(100)
    del a
    gc.collect()
    b.run_steps(100)
    ref = Sitl(SitlConfig(seed=5))
    ref.run_steps(200)
    np.testing.assert_array_equal(ref.truth.xi, b.truth.xi)
    assert b.diag()["now_us"] == ref.diag()["now_us"]


def test_a_freed_handle_selects_the_default_instance():
    """A handle kept across a garbage collection that freed its instance (Python's "select
    the one selected before") selects the default instance and never reads freed memory."""
    sitl = Sitl(SitlConfig(seed=3))
    lib, ffi = sitl.lib, sitl.ffi
    lib.ah_sim_instance_select(ffi.NULL)
    default = lib.ah_sim_instance_select(ffi.NULL)         # the default one is selected now
    a = lib.ah_sim_instance_new()
    b = lib.ah_sim_instance_new()
    assert a != ffi.NULL and b != ffi.NULL and a != b
    lib.ah_sim_instance_select(a)
    lib.ah_sim_instance_free(a)                             # freed while selected: the default takes over
    assert lib.ah_sim_instance_select(b) == default
    assert lib.ah_sim_instance_select(a) == b               # the stale handle ...
    assert lib.ah_sim_instance_select(ffi.NULL) == default  # ... selected the default instance
    lib.ah_sim_instance_free(a)                             # and a second free is ignored
    lib.ah_sim_instance_free(b)
    sitl.use()
    sitl.step()                                             # the Sitl's own board still steps


def test_a_device_made_on_a_dropped_sitls_board_keeps_it():
    """A device model made while a dropped Sitl's board is still selected holds that board: the
    garbage collection that frees the Sitl (it sits in reference cycles) leaves the model's state
    where it was, instead of the next call landing on the default board (a chain of no servos);
    the board goes with the last object that holds it."""
    from aerohook.fw import boards
    from aerohook.sim.devices.fast_xh430 import FastServos

    gc.collect()
    was_enabled = gc.isenabled()
    gc.disable()  # the collection happens where the test says, not at an allocation
    try:
        s = Sitl(SitlConfig(seed=4))
        ffi, lib = s.ffi, s.lib
        lib.ah_sim_instance_select(ffi.NULL)
        default = lib.ah_sim_instance_current()
        s.use()
        board = int(ffi.cast("uintptr_t", s._inst))
        alive = boards.live()
        s.self_ref = s  # a cycle: only the collector frees it
        del s
        servos = FastServos((1, 2))
        gc.collect()  # frees the Sitl; its board stays, held by the chain
        assert int(ffi.cast("uintptr_t", lib.ah_sim_instance_current())) == board
        assert boards.live() == alive
        servos.servos[0].set_joint(0.3, -0.2, time_s=0.01)
        assert servos.lib.ah_fast_dxl_count() == 2
        assert servos.servos[0].get("present_position") == 2048 + round(0.3 / (2 * np.pi / 4096))
        del servos
        gc.collect()  # the last holder gone: the board is freed and the default one selected
        assert boards.live() == alive - 1
        assert lib.ah_sim_instance_current() == default
    finally:
        if was_enabled:
            gc.enable()
