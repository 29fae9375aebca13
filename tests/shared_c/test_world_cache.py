"""ah_world_step_cached (the SITL's world step) against ah_world_step, the reference:
the cached first RK4 stage must give the same world and the same truth bit for bit,
whatever changes between steps (throttle every step, servo current held for a bus cycle
then changed, a wind written into the world's struct, the state replaced, the pallet
caught and carried), and the cache must really be used where nothing changed."""
from __future__ import annotations

import numpy as np

from aerohook.core.ffi import ffi, lib
from aerohook.sim.plant import PlantConfig
from aerohook.sim.world import World

from helpers.world_setup import DT, P, W, balanced_throttle, pass_through_loop


def _inputs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Throttles around hover changing every step; servo currents held for 5 steps."""
    rng = np.random.default_rng(seed)
    u = np.clip(balanced_throttle(1.05 * W) + rng.normal(0.0, 2.0, (n, 4)), 0.0, 100.0)
    i = np.repeat(rng.normal(0.0, 0.3, (n // 5 + 1, 2)), 5, axis=0)[:n]
    return u, i


def _twin(make) -> tuple[World, World]:
    a, b = make(), make()
    assert ffi.buffer(a._w)[:] == ffi.buffer(b._w)[:]
    return a, b


def _step_both(a: World, b: World, cache, u, cur, truth_a, truth_b, inp) -> None:
    """One step of a (reference, uncached) and b (cached) with the same input."""
    for k in range(4):
        inp.throttle[k] = float(u[k])
    inp.joint_cmd[0], inp.joint_cmd[1] = float(cur[0]), float(cur[1])
    inp.battery_v = 16.0
    assert lib.ah_world_step(a._w, inp, DT, truth_a) == 0
    assert lib.ah_world_step_cached(b._w, cache, inp, DT, truth_b) == 0


def _fly(a: World, b: World, n: int, seed: int, between=None) -> int:
    """n steps of both; returns how many steps found the cache valid; asserts the
    worlds and truths agree bytewise after every step."""
    cache = ffi.new("ah_world_cache_t *")
    inp = ffi.new("ah_plant_input_t *")
    ta, tb = ffi.new("ah_world_truth_t *"), ffi.new("ah_world_truth_t *")
    u, cur = _inputs(n, seed)
    hits = 0
    for k in range(n):
        if between is not None:
            between(k, a, b)
        # what the cached step checks: the world as the last truth left it, the same current
        same = bytes(ffi.buffer(ffi.addressof(cache, "world"))) == bytes(ffi.buffer(b._w))
        held = list(getattr(cache, "in").joint_cmd) == [float(cur[k][0]), float(cur[k][1])]
        hits += int(bool(cache.valid) and same and held)
        _step_both(a, b, cache, u[k], cur[k], ta, tb, inp)
        assert ffi.buffer(a._w)[:] == ffi.buffer(b._w)[:], f"world differs after step {k}"
        assert ffi.buffer(ta)[:] == ffi.buffer(tb)[:], f"truth differs after step {k}"
    return hits


def test_cached_steps_equal_the_reference_in_flight_with_rotor_lag():
    def make():
        w = World(P, PlantConfig(joint_input="current"), seed=4)
        w.place_on_ground(x=0.1, y=0.2)
        return w

    a, b = _twin(make)
    hits = _fly(a, b, 600, seed=1)  # take-off from the ground: feet in and out of contact
    # the current changes every 5th step: the other 4 of 5 reuse the last truth's stage
    assert 0.7 * 600 < hits < 0.85 * 600


def test_a_change_written_into_the_world_between_steps_is_seen():
    def make():
        w = World(P, PlantConfig(joint_input="current"), seed=5)
        w.place_on_ground()
        return w

    def between(k, a, b):
        if k % 50 == 25:  # the wind changed in the struct, as a scenario event does
            for w in (a, b):
                w._w.wp.wind_mean_W[0] = 0.01 * k
        if k == 300:  # the state replaced (ah_world_set_state)
            for w in (a, b):
                s = ffi.new("ah_plant_state_t *", w._w.plant)
                s.nu[0] = 0.3
                assert lib.ah_world_set_state(w._w, s) == 0

    a, b = _twin(make)
    _fly(a, b, 400, seed=2, between=between)


def test_cached_steps_equal_the_reference_through_a_pallet_catch():
    a, _, _ = pass_through_loop(0.0, attachment="pendulum", cfg=PlantConfig(joint_input="current"))
    b, _, _ = pass_through_loop(0.0, attachment="pendulum", cfg=PlantConfig(joint_input="current"))
    _fly(a, b, 800, seed=3)
    assert a.n_catches == b.n_catches


def test_cached_steps_equal_the_reference_without_rotor_lag():
    def make():
        w = World(P, PlantConfig(joint_input="current", rotor_lag=False), seed=6)
        w.place_on_ground()
        return w

    a, b = _twin(make)
    cache = ffi.new("ah_world_cache_t *")
    inp = ffi.new("ah_plant_input_t *")
    ta, tb = ffi.new("ah_world_truth_t *"), ffi.new("ah_world_truth_t *")
    u = balanced_throttle(1.05 * W)
    for _ in range(50):  # the same input every step (without rotor lag the throttle sets the speeds)
        _step_both(a, b, cache, u, (0.1, -0.1), ta, tb, inp)
    assert ffi.buffer(a._w)[:] == ffi.buffer(b._w)[:] and ffi.buffer(ta)[:] == ffi.buffer(tb)[:]
