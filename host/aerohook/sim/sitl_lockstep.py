"""The compiled lockstep stepper behind ``Sitl.step`` / ``Sitl.run_steps``
(firmware/hostlib/capi/lockstep_api.cpp): whole spans of 1 ms steps in one C call,
Python only at the edges.

A span does, step after step, what the Python step of ``Sitl`` does (chips <- truth with
the seeded noise, camera frame and ground-station heartbeat into the links, the firmware
passes, the XH430 exchange, the ESC decoders, the world step), in the same order and with
the same floating-point expressions; the noise comes from the Sitl's own buffered stream
of standard normals, so a run gives the same flight either way. What the firmware sent
comes back as byte chunks stamped with their step's time, handed to ``on_tx`` and the
ground-station parser after the span, as the Python step does after each step.

The marker camera model (drops and flips, drawn from the Sitl's own ah_rng_t), a camera
latency (frames held in a ring and delivered at their step) and silent servos run in the
span too. What needs Python inside the step (a signing ground station, a scenario hook
that replaces a per-step method, ``Sitl.force_python``) is left to the Python step.
``stop_on_text`` ends a span after any step whose USB bytes may hold a STATUSTEXT, so a
caller that must act on what the firmware says (a mission phase) sees it at the step the
step-by-step loop would.
"""
from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .sitl import Sitl

__all__ = ["Lockstep", "SAMPLE_DTYPE", "EVENT_DTYPE", "SETPOINT", "JOINT_TARGET"]

SETPOINT, JOINT_TARGET = 1, 2   # AH_LOCKSTEP_SETPOINT / _JOINT_TARGET

# ah_lockstep_sample_t / ah_lockstep_event_t as numpy records (layouts checked against the C structs)
SAMPLE_DTYPE = np.dtype([("xi", "f8", 9), ("nu", "f8", 8), ("est_xi", "f8", 9), ("q_des", "f8", 4),
                         ("joint_ref", "f8", 2), ("armed", "i4"), ("failsafe", "i4"), ("fs_action", "i4"),
                         ("contact", "i4"), ("pallet_contact", "i4"), ("pallet_carried", "i4"),
                         ("pallet_z", "f8")])
EVENT_DTYPE = np.dtype([("step", "u8"), ("kind", "i4"), ("pad", "i4"), ("v", "f8", 4)])

_SPAN_MAX = 5000                 # steps per C call at most (each call costs ~0.1 ms of Python)
_TX_CAP = 4 << 20                # bytes the links may send in one call
_CHUNK_CAP = 2 * _SPAN_MAX + 8   # two links per step
_ERRORS = {-1: (ValueError, "chip truth must be finite (specific force, rate, field or pressure)"),
           -2: (ValueError, "the XH430 exchange was refused (the firmware's servo UART has no baud rate?)"),
           -3: (ValueError, "the world step failed"),
           -4: (RuntimeError, "firmware link receive buffer full"),
           -5: (ValueError, "bad lockstep arguments"),
           -6: (RuntimeError, "more camera frames held back by the latency than the ring holds")}


# per-step methods of Sitl that scenario hooks replace on the instance
_HOOKABLE = frozenset({"_exchange_dxl", "_camera", "_set_chips", "_set_slow_chips", "send"})

class Lockstep:
    """The compiled stepper of one Sitl (its buffers, allocated once)."""

    def __init__(self, sitl: "Sitl") -> None:
        self.sitl = s = sitl
        ffi, c = s.ffi, s.cfg
        if ffi.sizeof("ah_lockstep_sample_t") != SAMPLE_DTYPE.itemsize or \
                ffi.sizeof("ah_lockstep_event_t") != EVENT_DTYPE.itemsize:
            raise ImportError("lockstep_api.h no longer has the layouts sitl_lockstep.py reads")
        self.cfg = cfg = ffi.new("ah_lockstep_config_t *")
        cfg.dt_us = c.dt_us
        cfg.camera_period_us = int(round(1e6 / c.camera_hz)) if c.camera_hz > 0 else 0
        cfg.heartbeat_period_us = int(round(1e6 / c.gcs_heartbeat_hz)) if c.gcs_heartbeat_hz > 0 else 0
        cfg.state_source_truth = int(c.state_source == "truth")
        cfg.hard_iron_on = int(tuple(c.mag_hard_iron) != (0.0, 0.0, 0.0))
        cfg.camera_sysid, cfg.camera_compid = s.pi.srcSystem, s.pi.srcComponent
        cfg.gcs_sysid, cfg.gcs_compid = s.gcs.srcSystem, s.gcs.srcComponent
        cfg.accel_sigma, cfg.gyro_sigma = c.accel_sigma, c.gyro_sigma
        cfg.camera_pos_sigma, cfg.camera_att_sigma = c.camera_pos_sigma, c.camera_att_sigma
        cfg.battery_v = c.battery_v
        from .sitl import _MAG_W
        for i in range(3):
            cfg.accel_bias[i], cfg.gyro_bias[i] = c.accel_bias[i], c.gyro_bias[i]
            cfg.mag_hard_iron[i], cfg.mag_W[i] = c.mag_hard_iron[i], _MAG_W[i]
        self.st = ffi.new("ah_lockstep_state_t *")
        self.span = sp = ffi.new("ah_lockstep_span_t *")
        self._tx = ffi.new("uint8_t[]", _TX_CAP)
        self._chunks = ffi.new("ah_lockstep_chunk_t[]", _CHUNK_CAP)
        sp.tx, sp.tx_cap = self._tx, _TX_CAP
        sp.chunks, sp.chunk_cap = self._chunks, _CHUNK_CAP
        # the world's C structs belong to the shared_c extension's ffi: handed over as addresses
        from .world import ffi as wffi
        self._wffi = wffi
        sp.world = ffi.cast("void *", int(wffi.cast("uintptr_t", s.world._w)))
        sp.truth = ffi.cast("void *", int(wffi.cast("uintptr_t", s.world._tr)))
        self._truth_size = wffi.sizeof("ah_world_truth_t")
        # the world's last truth derivative, reused as the next step's first RK4 stage when
        # nothing changed (ah_world_step_cached checks the whole world bytewise)
        self._world_cache = wffi.new("ah_world_cache_t *")
        sp.world_cache = ffi.cast("void *", int(wffi.cast("uintptr_t", self._world_cache)))
        self._noise: np.ndarray | None = None   # the Sitl's noise array the pointer below points into
        self._noise_ptr: Any = None
        self._run = s.lib.ah_lockstep_run
        if s._cam is not None:  # the marker camera model and its generator (the core's structs, by address)
            from ..core import ffi as core
            m, rng = s._cam[0], s._cam[1]
            cfg.cam_model = ffi.cast("void *", int(core.ffi.cast("uintptr_t", m)))
            cfg.cam_rng = ffi.cast("void *", int(core.ffi.cast("uintptr_t", rng)))
        self._late: Any = None   # ah_lockstep_late_t[] of the camera latency (allocated when needed)
        self.stop_on_text = False
        self.keep_ids: tuple[int, ...] = ()  # keep_frames
        self.timing = False   # the bench: time the noise draws between spans too (noise_ns)
        self.noise_ns = 0
        self.pallet: Any = None  # the PalletCamera whose frames the span makes (attach_pallet)
        self._pallet_late: Any = None

    def usable(self) -> bool:
        """The configuration runs in compiled spans (re-checked: a ground station may start signing)."""
        s = self.sitl
        # a scenario hook that replaces a per-step method on the instance (a held or re-stamped
        # camera, a custom chip feed) needs Python
        return (not s.force_python and not s.gcs.signing.sign_outgoing and not s.pi.signing.sign_outgoing
                and not (_HOOKABLE & s.__dict__.keys()))

    def keep_frames(self, ids) -> None:
        """Hand back only the USB link's MAVLink 2 frames of these message ids (at most 8) and
        nothing of the other links, for an ``on_tx`` that reads only those (a mission's ground
        station): the rest of the telemetry never reaches Python. Not while ``keep_messages``."""
        ids = tuple(sorted(int(i) for i in ids))
        if len(ids) > 8:
            raise ValueError("keep_frames: at most 8 message ids")
        self.keep_ids = ids

    # ------------------------------------------------------------------ pallet camera
    def attach_pallet(self, cam: Any) -> None:
        """The companion's pallet camera (sim.perturb.PalletCamera) made inside the spans from
        now on: its state (next exposure, frames held by the latency, normals) moves here, and
        the hook does nothing until detach_pallet() hands it back."""
        if self.pallet is not None:
            raise ValueError("a pallet camera is attached already")
        ffi, cfg, st, sp = self.sitl.ffi, self.cfg, self.st, self.span
        cfg.pallet_period_us, cfg.pallet_latency_us = cam.period_us, cam.latency_us
        cfg.pallet_tan_half_x, cfg.pallet_tan_half_y = math.tan(cam.HALF_X), math.tan(cam.HALF_Y)
        cfg.pallet_min_range, cfg.pallet_marker_dz = cam.MIN_RANGE, cam.MARKER_DZ
        cfg.pallet_sigma_per_m, cfg.pallet_yaw_sigma = cam.sigma_per_m, cam.yaw_sigma
        cap = cam.latency_us // cam.period_us + 4 + len(cam.queue)
        self._pallet_late = ffi.new("ah_lockstep_late_t[]", cap)
        sp.pallet_late, sp.pallet_late_cap = self._pallet_late, cap
        st.pallet_head, st.pallet_n, st.pallet_sent, st.pallet_next_us = 0, 0, cam.sent, cam.next_us
        for due, frame in cam.queue:
            slot = self._pallet_late[st.pallet_n]
            slot.due_us, slot.len = due, len(frame)
            ffi.memmove(slot.data, frame, len(frame))
            st.pallet_n += 1
        cam.queue.clear()
        self.pallet, cam.attached = cam, self

    def detach_pallet(self) -> None:
        """The pallet camera back to its Python hook, with what the spans left (frames in flight,
        normals drawn ahead)."""
        cam = self.pallet
        if cam is None:
            return
        ffi, st, sp = self.sitl.ffi, self.st, self.span
        self._pallet_from_c()
        held = []
        for i in range(st.pallet_n):
            slot = self._pallet_late[(st.pallet_head + i) % sp.pallet_late_cap]
            held.append((int(slot.due_us), ffi.buffer(slot.data, slot.len)[:]))
        cam.queue[:0] = held
        self.cfg.pallet_period_us = 0
        st.pallet_head, st.pallet_n = 0, 0
        sp.pallet_noise, sp.pallet_noise_n, sp.pallet_noise_i = self.sitl.ffi.NULL, 0, 0
        self.pallet, cam.attached = None, None

    def _pallet_noise_for(self, frames: int) -> None:
        """Normals of the pallet camera's own generator for ``frames`` frames, in span.pallet_noise."""
        cam, sp, ffi = self.pallet, self.span, self.sitl.ffi
        need, have = 4 * frames, len(cam.ahead) - cam.ahead_i
        if have < need:
            z = np.empty(have + max(64, need - have))
            z[:have] = cam.ahead[cam.ahead_i:]
            cam.rng.standard_normal(out=z[have:])
            cam.ahead, cam.ahead_i = z, 0
        sp.pallet_noise = ffi.cast("double *", ffi.from_buffer(cam.ahead))
        sp.pallet_noise_n, sp.pallet_noise_i = len(cam.ahead), cam.ahead_i

    def _pallet_from_c(self) -> None:
        cam, st = self.pallet, self.st
        cam.next_us, cam.sent, cam.ahead_i = int(st.pallet_next_us), int(st.pallet_sent), int(self.span.pallet_noise_i)

    # ------------------------------------------------------------------ noise
    def _noise_for(self, need: int) -> None:
        """At least ``need`` normals from the Sitl's position on, in span.noise (the array
        Sitl._gauss3 draws from: blocks of the seeded generator, consumed in order). What
        is drawn ahead is drawn in the same order whatever the block sizes (the generator
        has no cache), so the stream is the one of drawing the normals one call at a time."""
        s = self.sitl
        have = len(s._z) - s._zi
        if have < need:
            z = np.empty(have + max(s._NOISE_BLOCK, need - have))
            z[:have] = s._z[s._zi:]
            s.rng.standard_normal(out=z[have:])
            s._z, s._zi = z, 0
        sp = self.span
        if self._noise is not s._z:
            self._noise = s._z
            self._noise_ptr = s.ffi.cast("double *", s.ffi.from_buffer(s._z))
        sp.noise, sp.noise_n, sp.noise_i = self._noise_ptr, len(s._z), s._zi

    # ------------------------------------------------------------------ one call
    def run(self, n: int, events: np.ndarray | None = None, samples: np.ndarray | None = None) -> int:
        """n steps in spans; events (EVENT_DTYPE, absolute step numbers, sorted) applied on the
        way; samples (SAMPLE_DTYPE, n of them) filled. Returns n (raises on a failed step)."""
        s, ffi = self.sitl, self.sitl.ffi
        st, sp = self.st, self.span
        s.use()
        self._to_c()
        done = 0
        if events is not None and len(events):
            if events.dtype != EVENT_DTYPE:
                raise ValueError("events must be an EVENT_DTYPE array")
            events = np.ascontiguousarray(events)
        if samples is not None and (samples.dtype != SAMPLE_DTYPE or len(samples) < n or
                                    not samples.flags.c_contiguous):
            raise ValueError(f"samples must be a contiguous SAMPLE_DTYPE array of at least {n}")
        ev_steps = events["step"] if events is not None and len(events) else None
        cam_us = self.cfg.camera_period_us
        while done < n:
            k = min(n - done, _SPAN_MAX)
            # what k steps can take: accel and gyro every step, 6 more per camera frame
            # (at most one per step), and the 12 the span checks before each step
            frames = k if not cam_us else min(k, (k * self.cfg.dt_us) // cam_us + 2)
            if self.pallet is not None:
                self._pallet_noise_for(min(k, (k * self.cfg.dt_us) // self.pallet.period_us + 2))
            if self.timing:
                t0 = time.perf_counter_ns()
                self._noise_for(6 * k + 6 * frames + 12)
                self.noise_ns += time.perf_counter_ns() - t0
            else:
                self._noise_for(6 * k + 6 * frames + 12)
            if ev_steps is not None:
                rest = events[int(np.searchsorted(ev_steps, st.steps, side="left")):]  # sorted by step
                sp.events, sp.n_events = ffi.cast("ah_lockstep_event_t *", ffi.from_buffer(rest)), len(rest)
            else:
                sp.events, sp.n_events = ffi.NULL, 0
            sp.samples = (ffi.cast("ah_lockstep_sample_t *", ffi.from_buffer(samples[done:]))
                          if samples is not None else ffi.NULL)
            sp.tx_n, sp.chunk_n = 0, 0
            got = self._run(s._inst, self.cfg, st, sp, k)
            s._zi = sp.noise_i
            done += got
            self._from_c()
            if self.pallet is not None:
                self._pallet_from_c()
            self._deliver()
            s.raise_pending()
            if sp.error < 0:
                exc, text = _ERRORS.get(sp.error, (RuntimeError, f"lockstep error {sp.error}"))
                if sp.error == -3:
                    text += f" (ah_world_step status {sp.world_status}: bad throttle/current or a non-finite state)"
                raise exc(text)
            if sp.stopped:
                break
        return done

    # ------------------------------------------------------------------ edges
    def _to_c(self) -> None:
        s, st = self.sitl, self.st
        st.t_us, st.steps = s.t_us, s._steps
        st.next_cam_us, st.next_hb_us = s._next_cam_us, s._next_hb_us
        st.camera_sent = s.camera_frames["sent"]
        st.camera_seq, st.gcs_seq = s.pi.seq, s.gcs.seq
        c, cfg = s.cfg, self.cfg
        cfg.imu_frozen = int(s.imu_frozen) & 3
        for i in range(3):  # a bias step may have moved them since (sim.perturbations.gyro_bias_step)
            cfg.accel_bias[i], cfg.gyro_bias[i] = c.accel_bias[i], c.gyro_bias[i]
        # what a fault may have switched off since (camera_lost, gcs_lost)
        cfg.camera_period_us = int(round(1e6 / c.camera_hz)) if c.camera_hz > 0 else 0
        cfg.heartbeat_period_us = int(round(1e6 / c.gcs_heartbeat_hz)) if c.gcs_heartbeat_hz > 0 else 0
        cfg.dxl_silent = int(s.dxl_silent)  # servo_lost
        cfg.stop_on_text = int(self.stop_on_text)
        keep = self.keep_ids if not s.keep_messages else ()
        cfg.tx_keep_n = len(keep)
        for i, mid in enumerate(keep):
            cfg.tx_keep_ids[i] = mid
        st.camera_dropped, st.camera_flipped = s.camera_frames["dropped"], s.camera_frames["flipped"]
        self._late_to_c(c)
        # the truth the next step reads: the Sitl's (the world's struct already holds it when
        # the last span left it there and nobody took it out since)
        if s.__dict__.get("_truth") is not None:
            raw = s._truth.__dict__.get("_raw")
            if raw is None:
                raw = s.world.truth().__dict__["_raw"]
            self._wffi.memmove(s.world._tr, raw.base, self._truth_size)

    def _from_c(self) -> None:
        s, st = self.sitl, self.st
        s.t_us, s._steps = int(st.t_us), int(st.steps)
        s._next_cam_us, s._next_hb_us = int(st.next_cam_us), int(st.next_hb_us)
        s.camera_frames["sent"] = int(st.camera_sent)
        s.camera_frames["dropped"], s.camera_frames["flipped"] = int(st.camera_dropped), int(st.camera_flipped)
        s.pi.seq, s.gcs.seq = int(st.camera_seq), int(st.gcs_seq)
        s.throttle[:] = s.ffi.unpack(st.throttle, 4)
        s.joint_current[:] = s.ffi.unpack(st.joint_current, 2)
        s._truth_in_world()  # built from the world's struct when someone reads it

    def _late_to_c(self, c: Any) -> None:
        """The camera latency into the config, with a ring that holds every frame in flight
        (the frames the Python step still held go in first)."""
        st, sp, ffi = self.st, self.span, self.sitl.ffi
        lat_us = int(round(c.camera_latency_s * 1e6))
        self.cfg.camera_latency_us = lat_us
        need = (lat_us * max(c.camera_hz, 0.0) // 1_000_000 + 4) if lat_us else 0
        held = self.sitl._cam_late
        need = int(max(need, len(held) + st.late_n + 1 if (held or st.late_n) else 0))
        if need > sp.late_cap:
            self.hand_back()
            self._late = ffi.new("ah_lockstep_late_t[]", need)
            sp.late, sp.late_cap = self._late, need
            st.late_head, st.late_n = 0, 0
        for due, frame in held:  # oldest first, behind what the ring already holds
            slot = self._late[(st.late_head + st.late_n) % sp.late_cap]
            slot.due_us, slot.len = due, len(frame)
            ffi.memmove(slot.data, frame, len(frame))
            st.late_n += 1
        held.clear()

    def hand_back(self) -> None:
        """The frames the ring holds back into the Python step's queue (before a Python step)."""
        st, sp, ffi = self.st, self.span, self.sitl.ffi
        held = self.sitl._cam_late
        out = []
        for i in range(st.late_n):
            slot = self._late[(st.late_head + i) % sp.late_cap]
            out.append((int(slot.due_us), ffi.buffer(slot.data, slot.len)[:]))
        held[:0] = out
        st.late_head, st.late_n = 0, 0

    def _deliver(self) -> None:
        """The link bytes of the span, step by step, as the Python step hands them on."""
        s, sp = self.sitl, self.span
        on_tx, keep = s.on_tx, s.keep_messages
        if not sp.chunk_n or (on_tx is None and not keep):
            return
        data = s.ffi.buffer(self._tx, sp.tx_n)[:]
        for i in range(sp.chunk_n):
            ch = self._chunks[i]
            part = data[ch.offset:ch.offset + ch.len]
            if on_tx is not None:
                on_tx(int(ch.link), part, int(ch.t_us))
            if ch.link == 0 and s.keep_messages:
                s.received.extend(s.gcs_rx.parse_buffer(part) or [])


