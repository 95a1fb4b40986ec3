"""The vehicle simulator: settle phase, drive (profile or commanded speed), resumable runs that yield
:class:`Snapshot` columns named exactly like the message fields of ``track_msgs``.

Time: :meth:`Simulator.settle` integrates ``simulation.settle_time`` seconds from the assembled
state with gravity on and the sprocket held to the chassis, then restarts the clock (t = 0,
step = 0) and caches that settled state; :meth:`Simulator.reset` returns to it instantly. The
drive profile (cosine ramp from rest to ``drive.sprocket_speed`` over ``drive.ramp_time``)
starts at t = 0. :meth:`Simulator.set_sprocket_speed` switches to following a commanded speed with
the acceleration bounded by ``drive.max_acceleration``.

Sign convention of the drive: a positive sprocket speed means forward travel (+x), i.e. the
sprocket turns clockwise relative to the chassis (``omega_3 - omega_2 = -speed``).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from track_core.contract import GROUND, LOWER_ROLLERS
from track_sim import derived, slides
from track_sim import dynamics as dyn
from track_sim.contact import CF_DELTA, CF_K
from track_sim.drive import drive_command_acc
from track_sim.model import D_ACC, D_AMAX, D_CMD, D_MODE, D_OMEGA, D_W0, P_SUBSTEPS
from track_sim.system import MultibodySystem, step_record
from track_sim.vehicle import Vehicle

__all__ = ["Simulator", "Snapshot"]

CONTACT_KINDS = ("ground", "tread", "seat", "flank", "tip")
_BODY_KEYS = ("body_id", "x", "y", "theta", "vx", "vy", "omega", "ax", "ay", "alpha")
_CONTACT_KEYS = ("link_id", "partner_id", "px", "py", "fx", "fy", "normal_force", "penetration")
_JOINT_KEYS = ("body_i", "body_j", "fx", "fy", "fx_local", "fy_local", "torque")
LOAD_KEYS = ("theta", "omega", "ax", "ay", "alpha", "pin_fx", "pin_fy", "pin_torque")
"""Per (step, link) columns of a :attr:`Snapshot.loads` block (the LinkLoads message fields)."""


@dataclass(frozen=True)
class Snapshot:
    """One consistent instant: positions, velocities, accelerations, contact and joint forces.

    ``bodies``, ``contacts``, ``joints`` are dicts of numpy arrays whose keys are exactly the
    fields of ``BodyStates``, ``ContactForces``, ``JointForces`` (see ``msg_defs/msg``). The other
    attributes are extras: ``contact_kind`` (index into ``CONTACT_KINDS`` per contact),
    ``sprocket_speed`` (actual, rad/s, forward positive), ``sprocket_speed_command`` (rad/s),
    ``drive_torque`` (N m, moment of the drive on the sprocket about +z).

    ``loads`` (with ``run(..., record=True)``; else None): the loads of every link at each
    integration step since the previous snapshot, this instant last, as the columns of the
    ``LinkLoads`` message: ``n_steps``, ``dt``, ``link_id`` (chain order), per (step, link)
    step-major ``theta omega ax ay alpha`` and the front pin's ``pin_fx pin_fy`` (joint force on
    the link, ground frame, N) and ``pin_torque`` (its moment on the link about z, N m);
    ``contact_end`` (contacts after each step, cumulative) and per contact ``contact_link_id
    contact_partner_id px py fx fy`` (as in ContactForces).
    """

    t: float
    step: int
    bodies: dict
    contacts: dict
    joints: dict
    contact_kind: np.ndarray
    sprocket_speed: float
    sprocket_speed_command: float
    drive_torque: float
    loads: dict | None = None


class Simulator:
    """Simulates a :class:`~track_sim.vehicle.Vehicle`.

    ``Simulator(veh)`` uses ``simulation.dt``; ``Simulator(veh, dt=...)`` overrides it.
    """

    def __init__(self, vehicle: Vehicle, dt: float | None = None):
        self.vehicle = vehicle
        self._dt = float(vehicle.cfg.simulation.dt if dt is None else dt)
        if not self._dt > 0.0:
            raise ValueError(f"dt must be positive, got {self._dt}")
        self.system = MultibodySystem(vehicle.model, vehicle.q0, self._dt, drive=vehicle.drive_state())
        self._assembled = self.system.state_copy()
        self._settled: dict | None = None
        self.settle_report: dict = {}
        self._body_ids = vehicle.body_ids.copy()
        m, order = vehicle.model, vehicle.joint_order
        pairs = np.concatenate([m.jb, m.sb])[order]  # the contract's order (a slide's body_i is the slider)
        self._body_i = (pairs[:, 0] + 1).astype(np.uint16)
        self._body_j = (pairs[:, 1] + 1).astype(np.uint16)
        self._joint_order = None if np.array_equal(order, np.arange(order.size)) else order

    # --- properties ------------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        """Degrees of freedom: 162 coordinates - 108 constraints = 54 (55 with the idler on the
        tensioner: its pin's 2 rows become the slide's 1)."""
        return self.vehicle.dof

    @property
    def n_coordinates(self) -> int:
        return self.vehicle.n_coordinates

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def t(self) -> float:
        return self.system.t

    @property
    def step(self) -> int:
        return self.system.step

    @property
    def event_substeps(self) -> int:
        """K: a step at a contact event is redone as K sub-steps of dt / K (1: never;
        :mod:`track_sim.events`, ``simulation.event_substeps``)."""
        return max(1, int(self.system.model_arrays.par[P_SUBSTEPS]))

    @property
    def redone_steps(self) -> int:
        """Steps redone as sub-steps since the settled start."""
        return int(self.system.ints[dyn.I_REDONE])

    @property
    def settled(self) -> bool:
        return self._settled is not None

    @property
    def sprocket_speed(self) -> float:
        """Actual (prescribed) sprocket speed relative to the chassis now (rad/s, forward > 0)."""
        return float(self.system.drive[D_OMEGA])

    @property
    def sprocket_speed_command(self) -> float:
        """The speed the drive is heading for (rad/s): the command, or the profile's target."""
        d = self.system.drive
        mode = int(d[D_MODE])
        return float(d[D_CMD] if mode == 2 else (d[D_W0] if mode == 1 else 0.0))

    @property
    def skip_count(self) -> int:
        """Seat contacts so far that broke the engagement invariant ``(space - 2 pin) mod 21``
        (0 = no pin ever skipped a tooth)."""
        return int(self.system.ints[dyn.I_SKIPS])

    @property
    def first_skip(self) -> tuple[int, int] | None:
        """(step, link id) of the first invariant violation, or None."""
        if self.skip_count == 0:
            return None
        return int(self.system.ints[dyn.I_SKIP_STEP]), int(self.system.ints[dyn.I_SKIP_BODY]) + 1

    @property
    def max_constraint_violation(self) -> float:
        """Largest max|C| accepted by the position projection since the last reset (m)."""
        return float(self.system.flts[dyn.F_MAXVIOL])

    @property
    def projection_iterations(self) -> tuple[float, int]:
        """(mean, max) Newton iterations of the position projection per step."""
        n = max(self.step, 1)
        return float(self.system.ints[dyn.I_ITERS]) / n, int(self.system.ints[dyn.I_MAXITERS])

    # --- control ---------------------------------------------------------------------------------
    def settle(self) -> dict:
        """Run the settle phase from the assembled state (gravity, sprocket held, no drawbar) for
        ``simulation.settle_time``; then t = 0, step = 0, drive profile armed; the state is cached
        for :meth:`reset`. A second call just restores the cached state. Returns (and keeps as
        ``settle_report``) the settled figures: ``ground_force_ratio`` (sum of vertical ground
        forces / total weight), ``pretension`` (N, mean upper-span tension), ``span_tensions``
        (N, per region), ``roller_loads`` (N, normal force per lower roller 5..11), ``tensioner``
        (:meth:`tensioner`)."""
        if self._settled is not None:
            self.reset()
            return self.settle_report
        s = self.system
        s.restore(self._assembled)
        drive = s.drive.copy()
        s.drive[D_MODE] = 0.0
        s.prepare()
        s.advance(int(round(self.vehicle.cfg.simulation.settle_time / self._dt)))
        s.drive[:] = drive  # profile from t = 0, phi = 0 (the held relative angle)
        s.flts[dyn.F_T] = 0.0
        s.flts[dyn.F_MAXVIOL] = 0.0
        s.ints[:] = 0
        s.work[:] = 0.0
        s.prepare()
        self._settled = s.state_copy()
        snap = self.snapshot()
        c = snap.contacts
        weight = self.vehicle.total_mass * self.vehicle.cfg.simulation.gravity
        spans = derived.span_tensions(self.vehicle, snap)
        self.settle_report = {
            "ground_force_ratio": float(c["fy"][c["partner_id"] == GROUND].sum() / weight),
            "pretension": spans["upper"], "span_tensions": spans,
            "roller_loads": {int(r): float(c["normal_force"][c["partner_id"] == r].sum()) for r in LOWER_ROLLERS},
            "pin_gaps": derived.pin_gaps(self.vehicle, snap), "tensioner": self.tensioner()}
        return self.settle_report

    def reset(self) -> None:
        """Back to the settled initial state (or the assembled one if never settled)."""
        self.system.restore(self._settled if self._settled is not None else self._assembled)

    def set_sprocket_speed(self, omega: float) -> None:
        """Command a sprocket speed (rad/s, forward > 0); the drive follows it with
        ``|acceleration| <= drive.max_acceleration`` from the current speed."""
        d = self.system.drive
        d[D_MODE] = 2.0
        d[D_CMD] = float(omega)
        d[D_AMAX] = float(self.vehicle.cfg.drive.max_acceleration)
        d[D_ACC] = drive_command_acc(d, self._dt)
        self.system.prepare()

    def span_tensions(self) -> dict[str, float]:
        """Mean chain tension (N) per region now (sprocket, upper, idler, ground, lower)."""
        return derived.span_tensions(self.vehicle, self.snapshot())

    def tensions(self, snap: Snapshot | None = None) -> dict[str, float]:
        """Chain tension figures for reports: ``span_<region>`` (N, mean per region of ``snap``,
        default now; :func:`track_sim.derived.span_tensions`, NaN where none) and, with the idler on
        the tensioner, ``tensioner_force`` (N) and ``idler_travel`` (m) now (:meth:`tensioner`)."""
        spans = derived.span_tensions(self.vehicle, self.snapshot() if snap is None else snap)
        out = {f"span_{k}": v for k, v in spans.items()}
        ten = self.tensioner()
        if ten:
            out.update(tensioner_force=ten["force"], idler_travel=ten["travel"])
        return out

    def tensioner(self) -> dict[str, float]:
        """The idler's recoil spring now (``idler.mount: tensioner``): ``force`` (N, its push on the
        idler along the slide, away from the sprocket), ``travel`` (m, from the installed position,
        + away from the sprocket) and ``rate`` (m/s); {} with a pinned idler."""
        s = self.system
        if s.model.sb.shape[0] == 0:
            return {}
        f, pos, rate = slides.force(s.model_arrays, s.arrays, 0)[:3]
        return {"force": float(f), "travel": float(pos), "rate": float(rate)}

    def state_copy(self) -> dict:
        """Deep copy of the complete state (positions ... drive, counters), for :meth:`restore`."""
        return self.system.state_copy()

    def restore(self, state: dict) -> None:
        """Return to a state from :meth:`state_copy` (instant)."""
        self.system.restore(state)

    # --- running ---------------------------------------------------------------------------------
    def advance(self, nsteps: int) -> None:
        """Integrate ``nsteps`` steps without snapshots (raises SimulationDiverged); the chassis
        load of this time is held over them."""
        self._set_chassis_load()
        self.system.advance(nsteps)

    def run(self, duration: float, every: int = 1, settle: bool = False, record: bool = False
            ) -> Iterator[Snapshot]:
        """Advance ``duration`` seconds (rounded to whole steps), yielding a :class:`Snapshot` at
        every step index that is a multiple of ``every`` (global step grid, so consecutive calls
        continue seamlessly). ``settle=True`` first runs :meth:`settle` if it has not run yet.
        ``record=True``: each snapshot carries the per-step ``loads`` of the steps since the
        previous one."""
        if settle and not self.settled:
            self.settle()
        every = max(int(every), 1)
        rec = step_record(self.vehicle.model, every * self.event_substeps) if record else None
        end = self.step + int(round(duration / self._dt))
        while self.step < end:
            n = min(every - self.step % every, end - self.step)
            self._set_chassis_load()
            self.system.advance(n, rec)
            if self.step % every == 0:
                snap = self.snapshot()
                if rec is not None:
                    snap = replace(snap, loads=self._loads(rec))
                    rec.count[0] = 0
                yield snap

    def set_chassis_wrench(self, fx: float, fy: float, mz: float) -> None:
        """A live external wrench on the chassis (chassis frame, about its centre of mass: N, N,
        N m), added to the configured ``chassis_load`` from the next block of steps on; held
        until set again (0, 0, 0 removes it)."""
        self._wrench = (float(fx), float(fy), float(mz))

    @property
    def chassis_wrench(self) -> tuple[float, float, float]:
        """The external wrench now on the chassis (chassis frame: force at ``chassis_load.point``,
        N; moment, N m), configured profile plus live wrench."""
        return tuple(float(x) for x in self.system.ext)

    def _set_chassis_load(self) -> None:
        """The configured chassis-load profile at this time plus the live wrench (moved from the
        centre of mass to the load point), held over the next block of steps."""
        if not self.settled:
            return
        fx, fy = self.vehicle.chassis_load(self.t)
        wx, wy, wm = getattr(self, "_wrench", (0.0, 0.0, 0.0))
        rx, ry = self.vehicle.cfg.chassis_load.point
        self.system.ext[:] = (fx + wx, fy + wy, wm - (rx * wy - ry * wx))

    def _loads(self, rec) -> dict:
        k, c = int(rec.count[0]), int(rec.contact_end[rec.count[0] - 1])
        if c >= rec.contact_ids.shape[0]:
            raise RuntimeError(f"step record: more than {rec.contact_ids.shape[0]} contacts in {k} steps")
        vals = rec.links[:k]
        out = {"n_steps": k, "dt": self._dt, "divisions": rec.divisions[:k].astype(np.uint8),
               "link_id": self.vehicle.link_ids.copy()}
        out.update({key: np.ascontiguousarray(vals[:, :, i]).ravel() for i, key in enumerate(LOAD_KEYS)})
        out["contact_end"] = rec.contact_end[:k].astype(np.uint32)
        out["contact_link_id"] = rec.contact_ids[:c, 0].astype(np.uint16)
        out["contact_partner_id"] = rec.contact_ids[:c, 1].astype(np.uint16)
        for i, key in enumerate(("px", "py", "fx", "fy")):
            out[key] = rec.contact_vals[:c, i].copy()
        return out

    def energy(self) -> dict[str, float]:
        """The energy audit of the run since the settled start (J): ``kinetic``, ``gravity``
        (potential), ``contact_elastic`` (sum of k delta^2 / 2 of the active contacts),
        ``tensioner_elastic`` (the recoil spring's, relative to its installed position; 0 when
        pinned) now, and the integrals so far: ``drive_work``, ``drawbar_work``, ``external_work``
        (of the chassis load; work on the system), ``damping``, ``friction``, ``pin_damping``,
        ``tensioner_damping`` (dissipated, >= 0)."""
        s = self.system
        kin, pot = s.energy()
        n = int(s.ncont[0])
        cf = s.cf[:n]
        w = s.work
        return {"kinetic": kin, "gravity": pot,
                "contact_elastic": float(0.5 * np.sum(cf[:, CF_K] * cf[:, CF_DELTA] ** 2)),
                "tensioner_elastic": s.spring_energy(),
                "drive_work": float(w[dyn.E_W_DRIVE]), "drawbar_work": float(w[dyn.E_W_DRAWBAR]),
                "damping": float(w[dyn.E_D_DAMP]), "friction": float(w[dyn.E_D_FRIC]),
                "pin_damping": float(w[dyn.E_D_PIN]), "external_work": float(w[dyn.E_W_EXT]),
                "tensioner_damping": float(w[dyn.E_D_SLIDE])}

    def snapshot(self) -> Snapshot:
        """The current instant as a :class:`Snapshot` (fresh arrays; one compiled export)."""
        s, m = self.system, self.vehicle.model
        bodies, con, cid, jf = dyn.export(s.model_arrays, s.arrays)
        if self._joint_order is not None:
            jf = jf[:, self._joint_order]
        ids = (cid[:2] + 1).astype(np.uint16)
        d = s.drive
        mode = int(d[D_MODE])
        return Snapshot(
            t=float(s.flts[dyn.F_T]), step=int(s.ints[dyn.I_STEP]),
            bodies=dict(zip(_BODY_KEYS, (self._body_ids.copy(), *bodies), strict=True)),
            contacts=dict(zip(_CONTACT_KEYS, (ids[0], ids[1], *con), strict=True)),
            joints=dict(zip(_JOINT_KEYS, (self._body_i.copy(), self._body_j.copy(), *jf), strict=True)),
            contact_kind=cid[2], sprocket_speed=float(d[D_OMEGA]),
            sprocket_speed_command=float(d[D_CMD] if mode == 2 else (d[D_W0] if mode == 1 else 0.0)),
            drive_torque=-float(s.lam[m.drow[0]]) if m.drow.size else 0.0)

    def __repr__(self) -> str:
        return f"Simulator(t={self.t:.4f} s, step={self.step}, dt={self._dt:g} s, dof={self.dof})"

