"""Stresses at every integration step of a recording: the offline pass behind the envelope
analysis (largest dynamic stress, the static analysis at every step, their ratio).

The input is the recorded stream of LinkLoads blocks (every step's loads). Per step and link:

1. :func:`project_block`: the loads read by the estimator's own kernel
   (:func:`track_fe.link_loads.accumulate_step`) onto a link model's unit-load tables, once with
   every load group (modal forces p, first n_modes columns, and static stresses H^T f) and once
   with the paper's static groups only (contact and joint forces);
2. the exact first-order-hold recursion of every mode (:class:`track_fe.duhamel.ModalFilter`),
   started at the static equilibrium of the first step as the estimator starts;
3. mode acceleration, sigma = H^T f + Psi^T (q - p / omega^2) (the dynamic stress), and the static
   stress of the static groups' loads.

The same tables give the free-free (inertia relief) pair or, with a
:class:`track_fe.supported.SupportedLinkModel`, the supported pair. This repeats the estimator's
arithmetic step by step (it only returns the last step of a block and the block's peak), so its
output at each block's last step must equal the estimator's: :func:`StepPass.run` callers compare
it with the recorded /track/link_stress, and the tests do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from track_fe.duhamel import ModalFilter
from track_fe.link_loads import LoadTables, accumulate_step, block_from_loads, step_of_rows
from track_fe.stress import von_mises

__all__ = ["project_block", "StepPass", "StepHistory"]


@numba.njit(cache=True)
def _project(T, B, chain_of, link_of, gravity, static_only, out):
    """out (n_steps, n_links, W): the loads of every step of block B on the tables T."""
    cs = np.empty((chain_of.size, 2))
    acc = np.zeros((1, chain_of.size, out.shape[2]))
    for k in range(B.kin.shape[0]):
        acc[:, :, :] = 0.0
        bad = accumulate_step(acc, False, static_only, T, B, k, chain_of, link_of, gravity, cs)
        if bad:
            return bad
        out[k] = acc[0]
    return 0


def project_block(tables: LoadTables, block, chain_of: np.ndarray, link_of: np.ndarray, gravity: float,
                  static_only: bool = False) -> np.ndarray:
    """(n_steps, n_links, W) the block's loads on the tables (W = n_modes + 6 n_mon: modal forces
    per unit modal mass, then static stresses Pa); ``static_only``: contact and joint loads only.
    ``block``: a :class:`~track_fe.link_loads.LoadBlock`. ValueError on an unknown contact partner."""
    out = np.zeros((block.n_steps, chain_of.size, tables.rail.shape[2]))
    bad = _project(tables, block, chain_of, link_of, float(gravity), bool(static_only), out)
    if bad:
        raise ValueError(f"LinkLoads: unknown contact partner_id {bad}")
    return out


@dataclass
class StepHistory:
    """Per step (n,) and link: ``vm_dynamic`` and ``vm_static`` (n, n_links, n_mon) Pa (float32),
    the step numbers ``step`` (n,; with :class:`StepPass` ``rows``, every row's end in steps, float:
    a sub-step j of K of step s is s - 1 + (j + 1) / K), and for the ``keep`` links the full columns: ``p`` (n, k, m)
    modal forces of every group, ``s_all`` and ``s_static`` (n, k, 6 n_mon) static stresses of
    every group and of the static groups, ``sigma`` (n, k, 6 n_mon) the dynamic stress; ``qd``
    (n_blocks, n_links, m): the modal state q - p / omega^2 at each block's last step."""

    step: np.ndarray
    vm_dynamic: np.ndarray
    vm_static: np.ndarray
    keep: tuple[int, ...] = ()
    p: np.ndarray | None = None
    s_all: np.ndarray | None = None
    s_static: np.ndarray | None = None
    sigma: np.ndarray | None = None
    qd: np.ndarray | None = None


class StepPass:
    """The per-step pass of one link model over a stream of LinkLoads blocks (see module doc).

    model: a LinkModel (free-free) or SupportedLinkModel; links: the link ids analysed; zeta:
    modal damping (default the model's); first_link / n_chain: the chain numbering of the blocks.
    """

    def __init__(self, model, links, step_dt: float, gravity: float, first_link: int, zeta: float | None = None,
                 keep=(), rows: bool = False):
        self.model = model
        self.links = np.asarray(links, dtype=np.int64)
        self.tables = LoadTables.of(model.tables, model.mesh.grouser_tips[:, 0], model.rail_cubic)
        self.m = model.n_modes
        self.w2 = model.omega**2
        self.psi = model.stress_shapes.reshape(self.m, -1)                   # (m, 6 n_mon)
        self.n_mon = len(model.monitored_elements)
        self.chain_of = (self.links - first_link).astype(np.int64)
        self.link_of = np.full(int(self.links.max()) + 1, -1, dtype=np.int64)
        self.link_of[self.links] = np.arange(self.links.size)
        self.gravity = float(gravity)
        self.zeta = model.zeta if zeta is None else float(zeta)
        self.filter = ModalFilter(model.omega, self.zeta, step_dt)
        self.keep = tuple(int(np.flatnonzero(self.links == k)[0]) for k in keep)
        self.rows = bool(rows)
        self._last: int | None = None

    def _advance(self, P: np.ndarray, first: int, divisions: np.ndarray) -> np.ndarray:
        """q (n_rows, L, m) through the block's modal forces P (rows: steps, or the sub-steps of
        dt / K of a redone step, ``divisions``); a static start at a gap."""
        p = P[..., : self.m]
        q = np.empty_like(p)
        a = 0
        if self._last is None or first != self._last + 1:
            self.filter.reset(q=p[0] / self.w2, v=np.zeros_like(p[0]), p=p[0])
            q[0] = p[0] / self.w2
            a = 1
        while a < p.shape[0]:                                    # runs of rows of one interval length
            d = int(divisions[a])
            other = np.flatnonzero(divisions[a:] != d)
            b = a + int(other[0]) if other.size else p.shape[0]
            q[a:b] = self.filter.run(p[a:b], h=self.filter.dt / d)
            a = b
        return q

    def block(self, cols: dict, last_step: int) -> dict[str, np.ndarray]:
        """One LinkLoads block (its columns; its last step ``last_step``): per step the dynamic
        and static stress components (n_steps, L, 6 n_mon) Pa, the modal forces p and the static
        stresses of every group, and ``pos`` (n,) where each output row ends, in steps (float).
        Sub-steps of a redone step (``divisions``) advance the filters at their own interval; the
        outputs are the step grid's (each step's last row), or with ``rows`` every row's (the
        sub-steps' instants too: a peak between two steps is not lost)."""
        B = block_from_loads(cols)
        n, row_step = step_of_rows(B.divisions)
        first = int(last_step) - n + 1
        P = project_block(self.tables, B, self.chain_of, self.link_of, self.gravity)
        Ps = project_block(self.tables, B, self.chain_of, self.link_of, self.gravity, static_only=True)
        q = self._advance(P, first, B.divisions)
        self._last = int(last_step)
        pos = first - 1 + np.cumsum(1.0 / B.divisions)          # where each row ends, in steps
        if n != B.n_steps:
            grid = np.r_[row_step[1:] != row_step[:-1], True]     # each step's last row
            pos[grid] = first + row_step[grid]                   # the step grid exactly
            if not self.rows:
                P, Ps, q, pos = P[grid], Ps[grid], q[grid], pos[grid]
        s_all = P[..., self.m:]
        sigma = s_all + (q - P[..., : self.m] / self.w2) @ self.psi
        return {"sigma": sigma, "static": Ps[..., self.m:], "p": P[..., : self.m], "s_all": s_all,
                "qd": q[-1] - P[-1, :, : self.m] / self.w2, "pos": pos}

    def run(self, blocks, last_steps, progress=None) -> StepHistory:
        """Every block in turn (a fresh start, then continuous); returns the :class:`StepHistory`."""
        self._last = None
        steps, vd, vs, qd, keep = [], [], [], [], {k: [] for k in ("p", "s_all", "static", "sigma")}
        for i, (cols, last) in enumerate(zip(blocks, last_steps)):
            out = self.block(cols, int(last))
            n = out["sigma"].shape[0]
            steps.append(out["pos"] if self.rows else np.arange(int(last) - n + 1, int(last) + 1))
            L = self.links.size
            qd.append(out["qd"])
            vd.append(von_mises(out["sigma"].reshape(n, L, self.n_mon, 6)).astype(np.float32))
            vs.append(von_mises(out["static"].reshape(n, L, self.n_mon, 6)).astype(np.float32))
            if self.keep:
                for k in keep:
                    keep[k].append(out[k][:, list(self.keep)])
            if progress is not None:
                progress(i)
        cat = {k: (np.concatenate(v) if v else None) for k, v in keep.items()}
        return StepHistory(np.concatenate(steps), np.concatenate(vd), np.concatenate(vs), self.keep,
                           cat["p"], cat["s_all"], cat["static"], cat["sigma"], np.stack(qd))
