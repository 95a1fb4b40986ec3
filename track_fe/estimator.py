"""StressEstimator: the rigid simulation's loads in, link stresses out (streaming).

The same object runs in the live stress node and in the offline batch path, so a replay of a
recorded stream gives the live stresses again. Its input is a block of integration steps (the
``LinkLoads`` message: every step's loads reach the modal filters), or one instant of the state
messages (a block of one step, the interval since the previous one taken linear). Per step and
monitored link (:mod:`track_fe.streaming`):

1. loads: contacts, pin forces and torques and the floating-frame body loads of the link, mapped
   through the precomputed unit-load tables of :class:`track_fe.link.LinkModel` (modal forces
   Phi^T f and inertia-relief static stresses H^T f of the monitored elements);
2. modal filters: the exact first-order-hold recursion (:mod:`track_fe.duhamel`), one bank of
   (links x modes), or (groups x links x modes) when per-group responses are kept;
3. stresses by mode acceleration: sigma = H^T f + Psi^T (q - p / omega^2); the output is the
   stress of the block's last step (von Mises, principal stresses, tau_max) and
   ``von_mises_peak``, the largest von Mises stress over the block's steps (the interval's peak).

Choices (documented here, configured in link_fe.yaml ``estimator``/``modal``):

* **start**: the filters start at the static equilibrium of the first step (q = p / omega^2,
  q' = 0): the output starts at the quasi-static stress and only the unknown dynamic part of the
  initial state rings out. ``start="rest"`` starts from q = q' = 0 instead (the plain Duhamel
  convention). ``warmup_steps``: samples until that start transient has decayed to
  ``warmup_decay`` at the lowest mode (ln(1/decay) / (zeta omega_1)), at least ``warmup_periods``
  periods of it; with zeta = 0 it never decays and only the minimum applies. Each output carries
  ``warmup`` = True during that window.
* **gaps**: the interval from the previous step to the first step of a block is (first -
  last) * step_dt. A longer one than expected (lost messages) is bridged as ONE interval with the
  forcing linear across it, using the exact recursion coefficients of that interval length
  (cached): the state stays finite and exact for linear forcing. A gap longer than ``max_gap``,
  or a step that goes back, restarts the filters (warm-up again); the same step again returns the
  previous output.
* **damping**: one modal damping ratio for every mode (``modal.damping_ratio``).
* **groups** (``groups=True``): the loads of each group in :data:`LOAD_GROUPS` drive their own
  filter bank; a group's stress is its own inertia-relief response (the group's loads balanced by
  the rigid-body inertia of the link), and the groups sum to the total exactly. In the free-free
  (mean-axis) frame the ``inertia`` (rigid acceleration) and ``gravity`` groups are exactly zero:
  a free body under uniform acceleration or gravity alone is not stressed; their effect is the
  relief inside every other group. Per-group columns carry their own von Mises as their peak.
"""

from __future__ import annotations

import math

import numpy as np

from track_core.contract import DEFAULT_NUMBERING, BodyNumbering
from track_fe.duhamel import recursion_coefficients
from track_fe.full_field import displacement_field, nodal_loads
from track_fe.link import LinkModel
from track_fe.link_loads import (
    _G,
    LOAD_GROUPS,
    STATIC_GROUPS,
    LoadBlock,
    LoadTables,
    accumulate_step,
    block_from_loads,
    block_from_state,
    classify_loads,
    step_of_rows,
)
from track_fe.streaming import START_CONTINUE, START_REST, START_STATIC, BlockOutput, ModalState, advance_block
from track_fe.stress import measures

__all__ = ["StressEstimator", "LOAD_GROUPS", "STRESS_COMPONENTS", "classify_loads"]

STRESS_COMPONENTS = ("sxx", "syy", "szz", "sxy", "syz", "szx")


class StressEstimator:
    """Streaming dynamic stress estimator for the monitored links (see module doc).

    link: the :class:`LinkModel`; links: monitored link ids (default: every link of ``numbering``,
    the vehicle's :class:`~track_core.contract.BodyNumbering`); dt: nominal sample interval (s,
    1 / publish rate); step_dt: duration of one unit of ``step`` (s, the simulation's integration
    step; default dt, i.e. step counts samples); gravity m/s^2 (ground -y); zeta: modal damping
    ratio (default: link_fe.yaml); groups: keep per-group responses (7x the filter cost); start:
    "static" or "rest".
    """

    def __init__(self, link: LinkModel, links=None, dt: float = 1e-3, gravity: float = 9.81,
                 zeta: float | None = None, step_dt: float | None = None, groups: bool = False, start: str = "static",
                 numbering: BodyNumbering = DEFAULT_NUMBERING):
        if start not in ("static", "rest"):
            raise ValueError("start must be 'static' or 'rest'")
        self.link, self.numbering = link, numbering
        self.links = np.array(list(numbering.links if links is None else links), dtype=np.int64)
        if self.links.size == 0 or not numbering.is_link(self.links).all():
            raise ValueError(f"monitored links must be in {numbering.first_link}..{numbering.last_link}")
        self.dt = float(dt)
        self.step_dt = self.dt if step_dt is None else float(step_dt)
        self.stride = max(1, int(round(self.dt / self.step_dt)))
        self.gravity = float(gravity)
        self.zeta = link.zeta if zeta is None else float(zeta)
        self.groups, self.start = bool(groups), start
        self.n_groups = len(LOAD_GROUPS) if groups else 1
        self._m = link.n_modes
        self._n_mon = len(link.monitored_elements)
        self._w2 = link.omega**2
        self._tables = LoadTables.of(link.tables, link.mesh.grouser_tips[:, 0], link.rail_cubic)
        self.max_gap = float(link.config.estimator.max_gap)
        self.warmup_time = self._warmup_time(link.config.estimator, float(link.omega[0]))
        self.warmup_steps = int(math.ceil(self.warmup_time / self.dt - 1e-9))
        self._chain_of = (self.links - numbering.first_link).astype(np.int64)
        self._link_of = np.full(numbering.n_bodies + 1, -1, dtype=np.int64)
        self._link_of[self.links] = np.arange(self.links.size)
        self._link_col = np.repeat(self.links.astype(np.uint16), self._n_mon)
        self._elem_col = np.tile(np.array(link.monitored_elements, dtype=np.uint32), self.links.size)
        self._coef: dict[float, np.ndarray] = {}
        shape = (self.n_groups, self.links.size, self._m)
        W = self._tables.rail.shape[2]
        psi = np.ascontiguousarray(link.stress_shapes.reshape(self._m, -1))
        c = self._coefficients(self.step_dt)
        self._F = ModalState(c, c, c, self._w2, psi, np.zeros(shape), np.zeros(shape), np.zeros(shape))
        self._O = BlockOutput(np.zeros((self.n_groups, self.links.size, W)),
                              np.zeros((self.n_groups, self.links.size, 6 * self._n_mon)),
                              np.zeros((self.links.size, self._n_mon)), np.zeros((self.links.size, self._n_mon)),
                              np.zeros((self.links.size, self._n_mon), dtype=np.int64))
        self._last = None
        self.reset()

    def _warmup_time(self, cfg, w1: float) -> float:
        t_min = cfg.warmup_periods * 2 * np.pi / w1
        t_decay = math.log(1.0 / cfg.warmup_decay) / (self.zeta * w1) if self.zeta > 0 else 0.0
        return max(t_min, t_decay)

    def _coefficients(self, h: float) -> np.ndarray:
        """(8, groups x links x modes) recursion coefficients of an interval h, cached."""
        h = float(f"{h:.12g}")                                 # one entry per interval, whatever its rounding
        c = self._coef.get(h)
        if c is None:
            c8 = recursion_coefficients(self.link.omega, self.zeta, h)                  # (8, m)
            n = self.n_groups * self.links.size
            c = self._coef[h] = np.ascontiguousarray(np.tile(c8, (1, n)))
        return c

    # -- state -----------------------------------------------------------------------------------
    def reset(self) -> None:
        """Filters back to rest; the next update restarts them (warm-up again)."""
        for a in (self._F.q, self._F.v, self._F.p):
            a[...] = 0.0
        self._last_step: int | None = None
        self.samples = 0                 # samples since the last (re)start
        self.restarts = 0
        self.lost_samples = 0            # samples missing in gaps bridged so far
        self.last_gap = 0                # samples missing before the latest sample
        self.duplicates = 0              # repeated steps (answered with the previous output)
        self._last_out = None

    @property
    def q(self) -> np.ndarray | None:
        """Modal coordinates after the last update, (n_groups or 1, n_links, n_modes)."""
        return None if self._last is None else self._F.q.copy()

    @property
    def dynamic_correction(self) -> tuple[np.ndarray, np.ndarray]:
        """Of the last block, per (monitored link, monitored point): the largest |von Mises of the
        stress - von Mises of its quasi-static part H^T f| over its steps (Pa) and the step where
        it occurred (the dynamic part of the stress; see :mod:`track_fe.streaming`)."""
        if self._last is None:
            return self._O.dyn.copy(), self._O.dyn_k.copy()
        n, row_step = step_of_rows(self._last[0].divisions)
        return self._O.dyn.copy(), row_step[self._O.dyn_k] + (self._last_step - n + 1)

    @property
    def p(self) -> np.ndarray | None:
        """Modal forces per unit modal mass of the last update, same shape as :attr:`q`."""
        return None if self._last is None else self._F.p.copy()

    # -- loads -----------------------------------------------------------------------------------
    def _accumulate(self, B: LoadBlock, k: int, per_group: bool, static_only: bool) -> np.ndarray:
        acc = np.zeros((len(LOAD_GROUPS) if per_group else 1, self.links.size, self._tables.rail.shape[2]))
        self._check(B)
        bad = accumulate_step(acc, per_group, static_only, self._tables, B, k, self._chain_of, self._link_of,
                              self.gravity, np.empty((self.links.size, 2)))
        if bad:
            raise ValueError(f"ContactForces: unknown partner_id {bad}")
        return acc

    def _check(self, B: LoadBlock) -> None:
        n = self.numbering
        if B.link_id.size != n.n_links or not np.array_equal(B.link_id, np.arange(n.first_link, n.last_link + 1)):
            raise ValueError(f"LinkLoads: link_id must be the chain {n.first_link}..{n.last_link} in order")
        if B.contact_link.size and (B.contact_link.max() >= self._link_of.size or B.contact_link.min() < 0):
            raise ValueError("ContactForces: link_id outside the vehicle's links")

    def loads(self, bodies: dict, contacts: dict, joints: dict) -> dict[str, np.ndarray]:
        """The classified loads of one instant (see :func:`classify_loads`)."""
        return classify_loads(block_from_state(bodies, contacts, joints, self.numbering), 0, self.links,
                              self.gravity, self._tables)

    def modal_forces(self, bodies: dict, contacts: dict, joints: dict) -> np.ndarray:
        """(n_groups, n_links, n_modes) modal forces per unit modal mass of one instant."""
        B = block_from_state(bodies, contacts, joints, self.numbering)
        return self._accumulate(B, 0, self.groups, False)[..., : self._m]

    # -- stepping --------------------------------------------------------------------------------
    def update(self, bodies: dict, contacts: dict, joints: dict, step: int, by_group: bool = False) -> dict:
        """Advance the filters to this instant (the state messages' columns; the forcing taken
        linear from the previous instant); returns LinkStress columns (or, with ``by_group=True``
        and ``groups=True``, a dict group -> columns plus ``total``)."""
        return self._advance(block_from_state(bodies, contacts, joints, self.numbering), int(step), by_group,
                             expected=self.stride)

    def update_block(self, loads: dict, step: int, by_group: bool = False) -> dict:
        """Advance the filters through every integration step of a block (LinkLoads columns; its
        last step is ``step``); returns the LinkStress columns of that last step with the block's
        ``von_mises_peak`` (``by_group`` as in :meth:`update`)."""
        return self._advance(block_from_loads(loads), int(step), by_group, expected=1)

    def _advance(self, B: LoadBlock, step: int, by_group: bool, expected: int) -> dict:
        if by_group and not self.groups:
            raise ValueError("per-group responses need StressEstimator(..., groups=True)")
        if self._last_step is not None and step == self._last_step and self._last_out is not None \
                and self._last_out[0] == by_group:
            self.duplicates += 1                               # the same instant again: nothing advances
            return self._last_out[1]
        self._check(B)
        n_steps, _ = step_of_rows(B.divisions)
        sub = np.unique(B.divisions[B.divisions > 1])
        if sub.size > 1:
            raise ValueError(f"LinkLoads: sub-steps of different lengths in one block (divisions {sub.tolist()})")
        start, h = self._interval(step - n_steps + 1, expected)
        if start == START_CONTINUE:
            h -= self.step_dt * (1.0 - 1.0 / int(B.divisions[0]))  # the first row may be a sub-step
        c_sub = self._coefficients(self.step_dt / int(sub[0])) if sub.size else self._F.c_step
        F = self._F._replace(c_first=self._coefficients(h), c_sub=c_sub)
        bad = advance_block(self._tables, B, F, self._O, self._chain_of, self._link_of, self.gravity, self.groups,
                            start)
        if bad:
            self._last_step = None                             # the state is partly advanced: start over
            raise ValueError(f"ContactForces: unknown partner_id {bad}")
        self._last_step = step
        warm = self.samples < self.warmup_steps
        self.samples += 1
        self._last = (B, B.n_steps - 1)
        out = self._outputs(step, warm, by_group)
        self._last_out = (by_group, out)
        return out

    def _interval(self, first: int, expected: int) -> tuple[int, float]:
        """How the block's first step is reached: (start kind, interval length in s)."""
        self.last_gap = 0
        if self._last_step is not None:
            d = first - self._last_step
            h = d * self.step_dt
            if 0 < d and h <= self.max_gap * (1 + 1e-12):
                lost = d - 1 if expected == 1 else d - expected
                self.last_gap = max(0, int(round(lost / self.stride)))
                self.lost_samples += self.last_gap
                return START_CONTINUE, h
            self.restarts += 1
        self.samples = 0
        return (START_STATIC, self.step_dt) if self.start == "static" else (START_REST, self.dt)

    def _outputs(self, step: int, warm: bool, by_group: bool) -> dict:
        sig = self._O.sig
        total = sig.sum(axis=0) if self.groups else sig[0]
        peak = self._O.peak.ravel().copy()
        if not by_group:
            return self._columns(total, step, False, warm, peak)
        out = {g: self._columns(sig[i], step, False, warm) for i, g in enumerate(LOAD_GROUPS)}
        out["total"] = self._columns(total, step, False, warm, peak)
        return out

    def static(self, bodies: dict, contacts: dict, joints: dict, step: int | None = None) -> dict:
        """The paper's static analysis of one instant: contact and joint forces only (inertia,
        centrifugal and gravity terms neglected), inertia-relief static stresses; same columns,
        ``quasi_static`` True. Does not touch the filter state."""
        B = block_from_state(bodies, contacts, joints, self.numbering)
        return self._columns(self._accumulate(B, 0, False, True)[0, :, self._m:], step, True, False)

    def static_block(self, loads: dict, step: int | None = None) -> dict:
        """The paper's static analysis of the last step of a block (see :meth:`static`)."""
        B = block_from_loads(loads)
        return self._columns(self._accumulate(B, B.n_steps - 1, False, True)[0, :, self._m:], step, True, False)

    # -- outputs ---------------------------------------------------------------------------------
    def _columns(self, s: np.ndarray, step, quasi_static: bool, warmup: bool, peak: np.ndarray | None = None) -> dict:
        s = s.reshape(-1, 6)
        cols = {"step": int(step) if step is not None else 0, "link_id": self._link_col.copy(),
                "element_id": self._elem_col.copy()}
        st = np.ascontiguousarray(s.T)                         # (6, n): each component contiguous
        for k, name in enumerate(STRESS_COMPONENTS):
            cols[name] = st[k]
        cols.update(measures(s))
        cols["von_mises_peak"] = cols["von_mises"].copy() if peak is None else peak
        cols.update(quasi_static=quasi_static, warmup=bool(warmup), gap=int(self.last_gap))
        return cols

    # -- full fields (report figures) ------------------------------------------------------------
    def load_vector(self, link_id: int, groups=LOAD_GROUPS, loads: dict | None = None) -> np.ndarray:
        """Nodal forces (3 n_s,) on one monitored link at the last step (or ``loads``, from
        :meth:`loads`), summed over ``groups``, from the same tables' unprojected columns."""
        if loads is None:
            B, k = self._last
            loads = classify_loads(B, k, self.links, self.gravity, self._tables)
        li = int(np.flatnonzero(self.links == link_id)[0])
        return nodal_loads(self.link, loads, li, [_G[g] for g in groups], self._tables)

    def displacement(self, link_id: int, kind: str = "dynamic") -> np.ndarray:
        """(3 n_s,) displacement field (m, mean-axis frame) of one link at the last step:
        ``static`` (the paper's static analysis, contact + joint forces, inertia relief) or
        ``dynamic`` (all loads, mode acceleration with the link's current modal state)."""
        if self._last is None:
            raise RuntimeError("no instant yet: call update() first")
        if kind not in ("static", "dynamic"):
            raise ValueError("kind must be 'static' or 'dynamic'")
        li = int(np.flatnonzero(self.links == link_id)[0])
        f = self.load_vector(link_id, STATIC_GROUPS if kind == "static" else LOAD_GROUPS)
        modal = None if kind == "static" else (self._F.q.sum(axis=0)[li], self._F.p.sum(axis=0)[li])
        return displacement_field(self.link, f, modal)

    def field(self, link_id: int, kind: str = "dynamic") -> np.ndarray:
        """(n_elements, 6) element-average stresses (Pa) over the whole link at the last step
        (the paper's Figures 15-16), ``kind`` as in :meth:`displacement`."""
        return self.link.element_stresses(self.displacement(link_id, kind))
