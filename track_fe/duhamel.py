"""Modal Duhamel integration: the exact streaming recursion and the paper's Simpson reference.

Each retained mode obeys q'' + 2 zeta omega q' + omega^2 q = p(t), p the modal force per unit
modal mass (N/kg, with mass-normalised modes), q the modal coordinate (m kg^0.5), zero initial
state unless set. Between two samples p is taken linear (first-order hold). For such forcing the
state at the end of an interval h is an exact linear map of (q, q', p_start, p_end):

    q1 = c0 q0 + c1 v0 + c2 p0 + c3 p1,    v1 = c4 q0 + c5 v0 + c6 p0 + c7 p1

(Nigam & Jennings' recursion; its coefficients in closed form for any zeta >= 0 below). One step
costs 8 multiply-adds per mode, whatever h. :class:`ModalFilter` keeps the coefficients of each
interval length it has seen (a gap of n samples is one interval n dt), so a stream with dropped
samples stays exact for linear forcing across the gap.

:func:`duhamel_simpson` evaluates the convolution integral with Simpson's rule from the start at
every sample (the paper's method): O(N^2), kept as the reference.
"""

from __future__ import annotations

import numba
import numpy as np

from track_sim._jit import leaf

__all__ = ["ModalFilter", "duhamel_simpson", "recursion_coefficients", "impulse_response"]


def _damped_parts(omega: np.ndarray, zeta: np.ndarray, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """exp(-zeta w t) * (C, S) with C = cos(wd t), S = sin(wd t)/wd for zeta < 1 (wd = w
    sqrt(1 - zeta^2)); cosh/sinh for zeta > 1; (1, t) at zeta = 1. Overflow-safe."""
    w, z, t = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(zeta, dtype=float),
                                  np.asarray(t, dtype=float))
    Ec = np.empty(w.shape)
    Es = np.empty(w.shape)
    E = np.exp(-z * w * t)
    under = z < 1.0
    over = z > 1.0
    crit = ~(under | over)
    wd = w[under] * np.sqrt(1.0 - z[under] ** 2)
    Ec[under] = E[under] * np.cos(wd * t[under])
    Es[under] = E[under] * np.sin(wd * t[under]) / wd
    wo = w[over] * np.sqrt(z[over] ** 2 - 1.0)
    a = (wo - z[over] * w[over]) * t[over]           # <= 0
    b = -(wo + z[over] * w[over]) * t[over]
    Ec[over] = 0.5 * (np.exp(a) + np.exp(b))
    Es[over] = 0.5 * (np.exp(a) - np.exp(b)) / wo
    Ec[crit] = E[crit]
    Es[crit] = E[crit] * t[crit]
    return Ec, Es


def impulse_response(omega, zeta, t) -> np.ndarray:
    """Unit-impulse response g(t) of q'' + 2 zeta w q' + w^2 q = delta(t): exp(-zeta w t) sin(wd t)/wd."""
    return _damped_parts(omega, zeta, t)[1]


def recursion_coefficients(omega, zeta, h: float) -> np.ndarray:
    """Exact first-order-hold coefficients (8, *shape) for an interval h (s); see module doc."""
    w, z = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(zeta, dtype=float))
    if np.any(w <= 0) or np.any(z < 0):
        raise ValueError("need omega > 0 and zeta >= 0")
    Ec, Es = _damped_parts(w, z, h)
    wd2 = w * w * (1.0 - z * z)                       # omega_d^2, negative when overdamped

    def end_state(q0, v0, p0, p1):
        b = (p1 - p0) / h                             # forcing slope
        A = q0 - (p0 / w**2 - 2.0 * z * b / w**3)     # homogeneous amplitude (cos part)
        Bw = v0 + z * w * A - b / w**2                # omega_d times the sin amplitude
        q = A * Ec + Bw * Es + p1 / w**2 - 2.0 * z * b / w**3
        v = (Bw - z * w * A) * Ec - (z * w * Bw + A * wd2) * Es + b / w**2
        return q, v

    one, zero = np.ones(w.shape), np.zeros(w.shape)
    cols = [end_state(one, zero, zero, zero), end_state(zero, one, zero, zero),
            end_state(zero, zero, one, zero), end_state(zero, zero, zero, one)]
    return np.stack([c[0] for c in cols] + [c[1] for c in cols])


@leaf
def _run(c: np.ndarray, q: np.ndarray, v: np.ndarray, p_prev: np.ndarray, P: np.ndarray, Q: np.ndarray) -> None:
    """Advance flat states (n,) through the forcing rows P (T, n), writing q into Q (T, n)."""
    T, n = P.shape
    for t in range(T):
        for i in range(n):
            pn = P[t, i]
            qn = c[0, i] * q[i] + c[1, i] * v[i] + c[2, i] * p_prev[i] + c[3, i] * pn
            vn = c[4, i] * q[i] + c[5, i] * v[i] + c[6, i] * p_prev[i] + c[7, i] * pn
            q[i] = qn
            v[i] = vn
            p_prev[i] = pn
            Q[t, i] = qn


class ModalFilter:
    """Bank of exact recursive SDOF filters, one per mode (and per link, per load group, ...).

    omega (rad/s) and zeta (-) broadcast to the mode shape S; the state takes the broadcast shape
    of S and the first forcing sample (e.g. (n_links, n_modes) with omega of shape (n_modes,)).
    ``step(p)``: p is the forcing at the END of the step, the start value is the previous call's p
    (0 before the first call, or the value given to :meth:`reset`); returns q at the end of the
    step (a new array). ``step(p, h=...)`` steps an interval of another length, ``advance(p, n)``
    one of n dt (a gap of n - 1 lost samples); coefficients are cached per length.
    ``run(P)``, P of shape (n_steps, *state), is the same recursion over many samples in one call
    (numerically identical to repeated ``step``) and leaves the filter at the last sample.
    """

    def __init__(self, omega, zeta, dt: float):
        w, z = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(zeta, dtype=float))
        self.omega, self.zeta, self.dt = w.copy(), z.copy(), float(dt)
        if self.dt <= 0:
            raise ValueError("dt must be positive")
        self._coef_by_h: dict[float, np.ndarray] = {}
        self._flat_by_h: dict[float, np.ndarray] = {}
        self._shape: tuple[int, ...] | None = None
        self._q = self._v = self._p = None
        self.coefficients(self.dt)

    # -- coefficients ----------------------------------------------------------------------------
    def coefficients(self, h: float | None = None) -> np.ndarray:
        """(8, *S) recursion coefficients for an interval h (default dt), cached."""
        h = self.dt if h is None else float(h)
        if h <= 0:
            raise ValueError(f"interval must be positive, got {h}")
        c = self._coef_by_h.get(h)
        if c is None:
            c = self._coef_by_h[h] = recursion_coefficients(self.omega, self.zeta, h)
        return c

    def _flat(self, h: float) -> np.ndarray:
        c = self._flat_by_h.get(h)
        if c is None:
            c8 = self.coefficients(h)
            lead = (1,) * (len(self._shape) - self.omega.ndim)         # omega aligns with the trailing axes
            c8 = c8.reshape((8,) + lead + self.omega.shape)
            c = np.ascontiguousarray(np.broadcast_to(c8, (8,) + self._shape).reshape(8, -1))
            self._flat_by_h[h] = c
        return c

    # -- state -----------------------------------------------------------------------------------
    def _ensure(self, shape: tuple[int, ...]) -> None:
        if self._shape is None:
            full = np.broadcast_shapes(shape, self.omega.shape)
            self._shape = full
            n = int(np.prod(full))
            self._q, self._v, self._p = np.zeros(n), np.zeros(n), np.zeros(n)
        elif np.broadcast_shapes(shape, self._shape) != self._shape:
            raise ValueError(f"forcing of shape {shape} does not fit the filter state {self._shape}")

    @property
    def shape(self) -> tuple[int, ...] | None:
        """Shape of the state (None before the first sample or reset with a state)."""
        return self._shape

    @property
    def q(self) -> np.ndarray | None:
        """Current modal coordinates (copy)."""
        return None if self._q is None else self._q.reshape(self._shape).copy()

    @property
    def v(self) -> np.ndarray | None:
        """Current modal velocities (copy)."""
        return None if self._v is None else self._v.reshape(self._shape).copy()

    def reset(self, q=None, v=None, p=None, shape: tuple[int, ...] | None = None) -> None:
        """Back to rest (q = q' = 0, previous forcing 0), or to the given state; shape defaults to
        the broadcast of the given arrays (or stays undecided until the first sample)."""
        if q is None and v is None and p is None and shape is None:
            if self._q is not None:
                self._q[:] = 0.0
                self._v[:] = 0.0
                self._p[:] = 0.0
            return
        arrs = [np.asarray(a, dtype=float) for a in (q, v, p) if a is not None]
        shp = np.broadcast_shapes(self.omega.shape, *(a.shape for a in arrs), *(() if shape is None else (shape,)))
        if self._shape != shp:
            self._shape = None
            self._flat_by_h.clear()
        self._ensure(shp)
        for name, a in (("_q", q), ("_v", v), ("_p", p)):
            getattr(self, name)[:] = 0.0 if a is None else np.broadcast_to(np.asarray(a, float), shp).ravel()

    # -- stepping --------------------------------------------------------------------------------
    def step(self, p, h: float | None = None) -> np.ndarray:
        """Advance one interval (h s, default dt) to forcing p; returns q at its end."""
        p = np.asarray(p, dtype=float)
        self._ensure(p.shape)
        P = np.ascontiguousarray(np.broadcast_to(p, self._shape)).reshape(1, -1)
        Q = np.empty_like(P)
        _run(self._flat(self.dt if h is None else float(h)), self._q, self._v, self._p, P, Q)
        return Q.reshape(self._shape)

    def advance(self, p, n: int) -> np.ndarray:
        """One interval of n dt (n - 1 samples lost) with p linear across it; returns q."""
        if int(n) != n or n < 1:
            raise ValueError(f"n must be a positive integer, got {n}")
        return self.step(p, h=int(n) * self.dt)

    def run(self, P, h: float | None = None) -> np.ndarray:
        """Step through every row of P (n_steps, *state), intervals of h (default dt); returns Q of
        the same shape."""
        P = np.asarray(P, dtype=float)
        self._ensure(P.shape[1:])
        Pf = np.ascontiguousarray(np.broadcast_to(P, (P.shape[0],) + self._shape)).reshape(P.shape[0], -1)
        Q = np.empty_like(Pf)
        _run(self._flat(self.dt if h is None else float(h)), self._q, self._v, self._p, Pf, Q)
        return Q.reshape((P.shape[0],) + self._shape)


@numba.njit(cache=True)
def _simpson(g: np.ndarray, p: np.ndarray, dt: float, out: np.ndarray) -> None:
    """q_n = int_0^{t_n} g(t_n - tau) p(tau) dtau by Simpson's rule on samples p_0..p_n (p_0 = 0):
    1/3 rule for even n; 1/3 rule to n-3 and the 3/8 rule on the last three intervals for odd n;
    trapezoid for n = 1. g, p: (N+1,); out (N,) receives q_1..q_N."""
    N = p.size - 1
    for n in range(1, N + 1):
        if n == 1:
            s = 0.5 * (g[1] * p[0] + g[0] * p[1])
        else:
            m = n if n % 2 == 0 else n - 3
            s = 0.0
            if m > 0:
                s = g[n] * p[0] + g[n - m] * p[m]
                for k in range(1, m):
                    s += (4.0 if k % 2 else 2.0) * g[n - k] * p[k]
                s /= 3.0
            if m != n:
                s += 0.375 * (g[n - m] * p[m] + 3.0 * g[n - m - 1] * p[m + 1] + 3.0 * g[n - m - 2] * p[m + 2]
                              + g[0] * p[n])
        out[n - 1] = s * dt


def duhamel_simpson(omega, zeta, dt: float, P) -> np.ndarray:
    """Reference: the Duhamel integral from rest by Simpson's rule at every sample (the paper's
    method; O(N^2)). Same convention as :meth:`ModalFilter.run`: P (n_steps, *S), row k is the
    forcing at t = (k+1) dt, the forcing at t = 0 is 0. Returns Q (n_steps, *S)."""
    P = np.asarray(P, dtype=float)
    w, z = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(zeta, dtype=float))
    shape = np.broadcast_shapes(P.shape[1:], w.shape)
    Pb = np.broadcast_to(P, (P.shape[0],) + shape).reshape(P.shape[0], -1)
    wb = np.broadcast_to(w, shape).ravel()
    zb = np.broadcast_to(z, shape).ravel()
    N = P.shape[0]
    t = np.arange(N + 1) * dt
    Q = np.empty_like(Pb)
    col = np.empty(N)
    for i in range(Pb.shape[1]):
        g = impulse_response(wb[i], zb[i], t)
        p = np.concatenate(([0.0], Pb[:, i]))
        _simpson(g, p, float(dt), col)
        Q[:, i] = col
    return Q.reshape((N,) + shape)
