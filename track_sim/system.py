"""A planar multibody system in motion: the state arrays of a :class:`~track_sim.model.Model` and
the calls into the compiled kernels of :mod:`track_sim.dynamics`. Vehicle-independent (the
conservative hanging-chain check uses it directly); :class:`~track_sim.simulator.Simulator` adds
the vehicle around it."""

from __future__ import annotations

import numpy as np

from track_sim import dynamics as dyn
from track_sim import slides
from track_sim.contact import N_CF
from track_sim.drive import drive_targets
from track_sim.errors import SimulationDiverged
from track_sim.model import MAX_CONTACTS, N_DRIVE, Model, StateArrays, StepRecord

_STATE_KEYS = StateArrays._fields


class MultibodySystem:
    """State (q, v, a, multipliers, factor of S, contacts) of ``model`` and its time stepping.

    Body ids in errors are ``index + 1`` (index 0 is the ground, body 1).
    """

    def __init__(self, model: Model, q0: np.ndarray, dt: float, v0: np.ndarray | None = None,
                 drive: np.ndarray | None = None, t0: float = 0.0):
        self.model = model
        nb = model.nb
        self.q = np.array(q0, float).reshape(nb, 3)
        self.v = np.zeros((nb, 3)) if v0 is None else np.array(v0, float).reshape(nb, 3)
        self.a = np.zeros((nb, 3))
        self.lam = np.zeros(model.nrows)
        self.g = np.zeros((model.ent_row.shape[0], 3))
        self.band = np.zeros((model.nrows, model.bw_max + 1))
        self.aux = np.zeros((model.groups.shape[0], 9))
        self.drive = np.zeros(N_DRIVE) if drive is None else np.array(drive, float)
        self.cf = np.zeros((MAX_CONTACTS, N_CF))
        self.ci = np.zeros((MAX_CONTACTS, 4), np.int64)
        self.ncont = np.zeros(1, np.int64)
        self.ints = np.zeros(dyn.N_COUNTERS, np.int64)
        self.flts = np.zeros(dyn.N_SCALARS)
        self.flts[dyn.F_T] = t0
        self.flts[dyn.F_DT] = dt
        self.work = np.zeros(dyn.N_ENERGY)
        self.ext = np.zeros(3)
        self.hist = np.zeros((2, model.links.shape[0], 4))
        self.arrays = StateArrays(**{k: getattr(self, k) for k in _STATE_KEYS})  # the same arrays, for the kernels
        self.model_arrays = model.arrays
        self.saved = StateArrays(**{k: getattr(self, k).copy() for k in _STATE_KEYS})  # a step's start, to redo it
        self.no_record = step_record(model, 0)
        self.prepare()

    # --- kernels ---------------------------------------------------------------------------------
    def prepare(self) -> None:
        """Factor S and compute consistent accelerations/forces of the current (q, v)."""
        st = dyn.prepare(self.model_arrays, self.arrays)
        if st != dyn.S_OK:
            self._raise(st)

    def advance(self, nsteps: int, record: StepRecord | None = None) -> None:
        """Integrate ``nsteps`` steps (recording each into ``record`` if given, see
        :func:`step_record`); raises :class:`SimulationDiverged` on a diverging step."""
        if nsteps <= 0:
            return
        st = dyn.advance(int(nsteps), self.model_arrays, self.arrays, self.no_record if record is None else record,
                         self.saved)
        if st != dyn.S_OK:
            self._raise(st)

    def _raise(self, st: int) -> None:
        body = int(self.ints[dyn.I_BODY])
        partner = int(self.ints[dyn.I_PARTNER])
        quantity = dyn.STATUS_NAMES[st]
        body_id = body + 1 if st in (dyn.S_NAN, dyn.S_SPEED, dyn.S_PENETRATION) else None
        partner_id = partner + 1 if st == dyn.S_PENETRATION else None
        detail = {dyn.S_PENETRATION: "deeper than simulation.max_penetration",
                  dyn.S_SPEED: "faster than simulation.max_speed",
                  dyn.S_PROJECTION: "position projection did not reach the tolerance",
                  dyn.S_SINGULAR: f"S not positive definite at constraint row {body}"}.get(st, "")
        raise SimulationDiverged(self.t, self.step, body_id, quantity, float(self.flts[dyn.F_VALUE]), partner_id,
                                 detail)

    # --- state -----------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        return float(self.flts[dyn.F_T])

    @property
    def step(self) -> int:
        return int(self.ints[dyn.I_STEP])

    @property
    def dt(self) -> float:
        return float(self.flts[dyn.F_DT])

    def state_copy(self) -> dict:
        """A deep copy of the complete state (restorable with :meth:`restore`)."""
        return {k: getattr(self, k).copy() for k in _STATE_KEYS}

    def restore(self, state: dict) -> None:
        for k in _STATE_KEYS:
            getattr(self, k)[...] = state[k]

    def energy(self) -> tuple[float, float]:
        """(kinetic, gravitational potential) energy (J) of the moving bodies."""
        m = self.model
        inv = m.W
        mass = np.divide(1.0, inv, out=np.zeros_like(inv), where=inv > 0)
        kin = 0.5 * float(np.sum(mass * self.v ** 2))
        pot = float(np.sum(m.m * m.par[0] * self.q[:, 1]))
        return kin, pot

    def spring_energy(self) -> float:
        """Energy (J) stored in the slide springs relative to their installed positions (0 without
        slides; :func:`track_sim.slides.spring_energy`)."""
        m = self.model
        return slides.spring_energy(self.q, m.sb, m.su, m.sk)

    def constraint_violation(self) -> float:
        """max |C(q, t)| (m, rad) now."""
        from track_sim import joints

        m = self.model
        C = np.zeros(m.nrows)
        nd = m.db.shape[0]
        tau = np.zeros(max(nd, 1))
        td = np.zeros_like(tau)
        tdd = np.zeros_like(tau)
        drive_targets(self.drive, nd, tau, td, tdd)
        cs = np.zeros((m.nb, 2))
        joints.trig(self.q, cs)
        joints.residual(self.q, cs, m.jb, m.ju, m.jrow, m.db, m.drow, tau, C)
        slides.residual(self.q, cs, m.sb, m.su, m.srow, C)
        return float(np.max(np.abs(C))) if C.size else 0.0


def step_record(model: Model, steps: int, contacts_per_step: int = 256) -> StepRecord:
    """Empty per-step buffers for up to ``steps`` integration steps of ``model`` (0: records
    nothing). Each link's front-pin joint is the joint whose body_i it is and whose body_j is a
    link (the chain joints)."""
    links = model.links
    is_link = np.zeros(model.nb, bool)
    is_link[links] = True
    front = np.full(links.shape[0], -1, np.int64)
    for k in range(model.jb.shape[0]):
        i, j = model.jb[k]
        if is_link[i] and is_link[j]:
            front[np.flatnonzero(links == i)[0]] = k
    if steps and (front < 0).any():
        raise ValueError("a link without a front-pin joint: not a closed chain")
    cap = int(steps) * contacts_per_step
    return StepRecord(np.zeros(1, np.int64), front, np.zeros((int(steps), links.shape[0], 8)),
                      np.zeros(int(steps), np.int64), np.zeros((cap, 2), np.int64), np.zeros((cap, 4)),
                      np.ones(int(steps), np.int64))
