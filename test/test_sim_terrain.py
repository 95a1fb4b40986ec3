"""The terrain contact against independent checks, on a single rigid block with the grouser tips
of a link (the simulator's kernels, the vehicle's ground contact parameters):

* a slope: the normal force is m g cos(a); friction holds below tan(a) = mu (only the creep of the
  regularised Coulomb law, ``v = eps tan a / sqrt(mu^2 - tan^2 a)``) and above it the block
  slides with ``a = g (sin a - mu cos a)``;
* a stone: the block lowered onto a stone lying on raised ground rests ``2 r`` above that ground
  (plus the tip offset, less the static penetration ``m g / k`` of the roller pair's stiffness);
* a step down: a block sliding off the edge (frictionless, rotation held by a huge inertia) lands
  after the ballistic fall time from its state at the last contact;
* the ISO 8608 random road: its displacement PSD matches ``G_d(n0) (n / n0)^-2`` with the class C
  value ``G_d(n0) = 256e-6 m^3`` of the standard (w = 2).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.signal import welch

from track_sim.model import (
    P_CG,
    P_CHASSIS_BODY,
    P_CONTACTS,
    P_CR,
    P_EPS,
    P_GRAVITY,
    P_GROUND,
    P_GX0,
    P_GY,
    P_KG,
    P_KR,
    P_MARGIN,
    P_MAXIT,
    P_MAXPEN,
    P_MAXSPEED,
    P_MU,
    P_PLATEY,
    P_RAILY,
    P_SPROCKET_BODY,
    P_TOL,
    build_model,
)
from track_sim.system import MultibodySystem
from track_sim.terrain import build_terrain, iso8608_profile, make_terrain

M, J, G = 18.7, 0.1088, 9.81             # one link of config/vehicle.yaml
KG, CG, GY = 1.0e6, 6.1e3, -0.055          # ground stiffness, damping per tip; tip y in the link frame
KR, CR = 2.5e7, 1.52e4                     # roller pair stiffness, damping: also a stone's
GX = (-0.065, 0.0, 0.065)
CF_RLX, CF_RLY, CF_FN, CF_FX, CF_FY = 0, 1, 12, 10, 11


def terrain_section(**kw) -> SimpleNamespace:
    """A ``terrain`` config section (the schema's defaults, then ``kw``)."""
    base = dict(kind="flat", csv_file="", iso_class="C", iso_seed=1, iso_wavelengths=(0.1, 20.0), iso_length=60.0,
                start=3.0, spacing=0.005, steps=(), bumps=(), stones=())
    return SimpleNamespace(**{**base, **kw})


def block(terrain, q, v=(0.0, 0.0, 0.0), mu=0.1, eps=1e-3, inertia=J, dt=2e-5) -> MultibodySystem:
    """A free link-sized block (body 1) with the three grouser tips over ``terrain``."""
    W = np.zeros((2, 3))
    W[1] = (1 / M, 1 / M, 1 / inertia)
    model = build_model(W, np.array([0.0, M]), [], [], [], links=[1], wheels=[], wheel_r=[])
    model.set_terrain(terrain)
    par = model.par
    par[P_CONTACTS], par[P_GROUND], par[P_SPROCKET_BODY], par[P_CHASSIS_BODY] = 1.0, 1.0, -1.0, -1.0
    par[P_TOL], par[P_MAXIT], par[P_MAXPEN], par[P_MAXSPEED], par[P_MARGIN] = 1e-12, 10, 0.05, 50.0, 0.01
    par[P_GRAVITY], par[P_GY], par[P_KG], par[P_CG], par[P_MU], par[P_EPS] = G, GY, KG, CG, mu, eps
    par[P_GX0:P_GX0 + 3] = GX
    par[P_KR], par[P_CR] = KR, CR
    q0 = np.array([[0.0, 0.0, 0.0], list(q)])
    v0 = np.array([[0.0, 0.0, 0.0], list(v)])
    return MultibodySystem(model, q0, dt, v0=v0)


def on_slope(angle: float, mu: float = 0.1) -> tuple[float, float, float]:
    """(normal force N, speed along the slope m/s at 0.25 s, acceleration 0.25-0.45 s) of the
    block released at rest on a slope ``angle`` (rad) through the origin, falling towards -x."""
    t = make_terrain([[-5.0, -5.0 * math.tan(angle)], [5.0, 5.0 * math.tan(angle)]])
    n = np.array([-math.sin(angle), math.cos(angle)])
    c = (1e-5 - GY) * n                     # tips 10 um above the slope
    s = block(t, (c[0], c[1], angle), mu=mu)
    along = np.array([math.cos(angle), math.sin(angle)])
    s.advance(12500)
    k = int(s.ncont[0])
    fn = float(s.cf[:k, CF_FN].sum())
    v1 = float(s.v[1, :2] @ along)
    s.advance(10000)
    v2 = float(s.v[1, :2] @ along)
    return fn, v1, (v2 - v1) / 0.2


@pytest.mark.parametrize("tan_a", [0.05, 0.2])
def test_block_on_slope(tan_a):
    a, mu, eps = math.atan(tan_a), 0.1, 1e-3
    fn, v, acc = on_slope(a, mu)
    assert fn == pytest.approx(M * G * math.cos(a), rel=5e-3)
    if tan_a < mu:                           # holds: only the regularised law's creep
        creep = eps * tan_a / math.sqrt(mu * mu - tan_a * tan_a)
        assert -v == pytest.approx(creep, rel=0.05)
        assert abs(acc) < 1e-3
    else:                                    # slides down (towards -x) with g (sin a - mu cos a)
        assert -acc == pytest.approx(G * (math.sin(a) - mu * math.cos(a)), rel=0.01)


def test_stone_lifts_block_by_its_diameter():
    r, ground = 0.05, 0.02
    t = build_terrain(terrain_section(steps=((-1.0, ground),), stones=((0.0, r),)))
    top = ground + 2 * r
    s = block(t, (0.0, top - GY + 1e-4, 0.0), mu=0.1, inertia=1e6)   # middle tip over the stone's top
    s.advance(20000)
    assert int(s.ncont[0]) == 1                                     # on the stone only
    assert s.q[1, 1] == pytest.approx(top - GY - M * G / KR, abs=2e-7)
    assert s.q[1, 1] - (ground - GY) > 2 * r - 1e-3                  # lifted off the ground by ~2 r


ALLOWANCE, RIDGE, RIDGE_X = 0.0334, 0.04, 0.0325   # tips to plate underside; a ridge's height and x


def ridge_terrain():
    """Level ground with a 40 mm ridge, 10 mm wide, under the gap between the middle and the front
    grouser of a link at x = 0: higher than the tips-to-plate allowance."""
    return make_terrain([[-1.0, 0.0], [RIDGE_X - 0.005, 0.0], [RIDGE_X, RIDGE], [RIDGE_X + 0.005, 0.0], [1.0, 0.0]])


@pytest.mark.parametrize("plate", [True, False], ids=["plate", "tips only"])
def test_a_ridge_between_two_grousers_carries_the_link_on_its_plate(plate):
    """A 40 mm ridge under the gap between the middle and the front grouser, higher than the 33.4 mm
    from the tips to the plate's underside: the link rests on its plate on the ridge's crest (one
    contact, sunk m g / k, on the tip line below the crest); with tips only it falls through the
    ridge onto its tips."""
    s = block(ridge_terrain(), (0.0, RIDGE - ALLOWANCE - GY + 1e-4, 0.0), mu=0.1, inertia=1e6)
    s.model.par[P_PLATEY] = GY + ALLOWANCE if plate else math.inf
    s.advance(20000)
    k = int(s.ncont[0])
    if plate:
        assert k == 1
        assert s.q[1, 1] == pytest.approx(RIDGE - ALLOWANCE - GY - M * G / KG, abs=2e-7)
        assert s.cf[0, CF_RLX] == pytest.approx(RIDGE_X - s.q[1, 0], abs=1e-7)    # below the crest
        assert s.cf[0, CF_RLY] == pytest.approx(GY, abs=1e-6)                     # on the tip line
    else:
        assert k == 3
        assert s.q[1, 1] == pytest.approx(-GY - M * G / (3 * KG), abs=2e-7)


def test_a_link_upside_down_over_a_ridge_does_not_touch_it_with_its_plate():
    """The plate contact is the underside's: a link turned over (on its way round the idler) with the
    ridge below its tip line, within its height, gets no ground contact."""
    s = block(ridge_terrain(), (0.0, 0.1, math.pi), mu=0.1, inertia=1e6)
    s.model.par[P_PLATEY], s.model.par[P_RAILY] = GY + ALLOWANCE, 0.075    # the ridge 82 mm in, within 97 mm
    s.advance(1)
    assert int(s.ncont[0]) == 0


def test_step_down_fall_time_is_free_fall():
    h, v0, x_step, dt = 0.05, 1.0, 0.2, 1e-5
    t = build_terrain(terrain_section(steps=((x_step, -h),)))
    y_rest = -GY - M * G / (3 * KG)
    s = block(t, (0.0, y_rest, 0.0), v=(v0, 0.0, 0.0), mu=0.0, inertia=1e6, dt=dt)
    leave = land = None
    for i in range(60000):
        s.advance(1)
        n = int(s.ncont[0])
        if leave is None and n == 0:
            leave = (i, float(s.q[1, 1]), float(s.v[1, 1]))
        elif leave is not None and n > 0:
            land = i
            break
    assert leave is not None and land is not None
    i0, y0, vy = leave
    drop = y0 - (-h - GY)                                          # tips down to the lower level
    t_fall = (vy + math.sqrt(vy * vy + 2 * G * drop)) / G
    assert (land - i0) * dt == pytest.approx(t_fall, rel=2e-3)
    assert t_fall == pytest.approx(math.sqrt(2 * h / G), rel=0.01)   # and that is about sqrt(2 h / g)


def test_iso8608_class_c_psd():
    x, y = iso8608_profile("C", 7, (0.2, 20.0), 500.0, 0.05)
    n, psd = welch(y, fs=1.0 / (x[1] - x[0]), nperseg=2048)        # one-sided, m^3 per cycle/m
    n, psd = n[1:], psd[1:]
    gd = 256e-6 * (n / 0.1) ** -2.0                                # ISO 8608 class C, w = 2
    for lo, hi in ((0.1, 0.4), (0.4, 1.6), (1.6, 4.0)):
        band = (n >= lo) & (n < hi)
        assert np.mean(psd[band] / gd[band]) == pytest.approx(1.0, rel=0.15), (lo, hi)


@pytest.mark.parametrize("x, steps, level", [(250.0, (), 0.0), (-250.0, (), 0.0), (250.0, ((1.0, 0.02),), 0.02),
                                             (-250.0, ((1.0, 0.02),), 0.0)])
def test_the_ground_goes_on_level_beyond_its_profile(x, steps, level):
    """The flat road's polyline ends 100 m out (50 m of padding beyond its points); a long run must
    not drive off it (a 10-min soak at 4.2 km/h did at 88 s and diverged)."""
    t = build_terrain(terrain_section(steps=steps))
    assert x > t.points[-1, 0] or x < t.points[0, 0]
    y_rest = level - GY - M * G / (3 * KG)
    s = block(t, (x, y_rest + 1e-5, 0.0), mu=0.1, inertia=1e6)
    s.advance(12500)
    k = int(s.ncont[0])
    assert k == 3
    assert float(s.cf[:k, CF_FN].sum()) == pytest.approx(M * G, rel=5e-3)
    assert s.q[1, 1] == pytest.approx(y_rest, abs=1e-5)
