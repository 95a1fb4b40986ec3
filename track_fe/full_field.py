"""Whole-link fields of one instant (the paper's Figures 15-16): the nodal load vector of the
classified loads (:func:`track_fe.link_loads.classify_loads`) from the link model's unprojected
unit-load columns, and the static or dynamic displacement field it gives."""

from __future__ import annotations

import numpy as np

from track_fe.link_loads import bearing_angle, rail_weights

__all__ = ["nodal_loads", "displacement_field"]

_G_ROLLER, _G_GROUND, _G_SPROCKET, _G_JOINT, _G_INERTIA, _G_CENTRIFUGAL, _G_GRAVITY = range(7)


def _rail(raw, L, li, T) -> np.ndarray:
    f = np.zeros((raw["rail"].shape[0], 3))
    n_x = raw["rail"].shape[1]
    sel = L["r_link"] == li
    for x, fx, fy in zip(L["r_x"][sel], L["r_fx"][sel], L["r_fy"][sel], strict=True):
        iw = rail_weights(float(x), T.rail_x0, T.rail_dx, n_x, T.rail_cubic)
        d = sum(w * raw["rail"][:, i].toarray()[:, 0] for i, w in zip(iw[::2], iw[1::2], strict=True) if w != 0.0)
        f[:, 0] += d * fx
        f[:, 1] += d * fy
    return f.ravel()


def _ground(raw, L, li) -> np.ndarray:
    f = np.zeros((raw["ground"].shape[0], 3))
    sel = L["g_link"] == li
    for k, fx, fy in zip(L["g_k"][sel], L["g_fx"][sel], L["g_fy"][sel], strict=True):
        f[:, 0] += raw["ground"][:, k] * fx
        f[:, 1] += raw["ground"][:, k] * fy
    return f.ravel()


def _bearings(raw, L, li, groups, T) -> np.ndarray:
    f = np.zeros(raw["torque"].shape[0])
    sel = (L["b_link"] == li) & np.isin(L["b_grp"], groups)
    nd = T.bearing.shape[1]
    for s, fx, fy in zip(L["b_site"][sel], L["b_fx"][sel], L["b_fy"][sel], strict=True):
        k = min(int(bearing_angle(fy, fx) / T.bearing_step), nd - 1)
        a, b = T.bearing_inv[s, k] @ np.array([fx, fy])
        B = raw["bearing"][s]
        f += a * B[:, k].toarray()[:, 0] + b * B[:, (k + 1) % nd].toarray()[:, 0]
    if _G_JOINT in groups:
        sel = L["t_link"] == li
        for s, mz in zip(L["t_site"][sel], L["t_mz"][sel], strict=True):
            f += raw["torque"][:, s] * mz
    return f


def nodal_loads(link, L: dict, li: int, groups, T) -> np.ndarray:
    """Nodal forces (3 n_s,) on monitored link index ``li`` of the classified loads ``L``, summed
    over the load groups ``groups`` (indices into LOAD_GROUPS); ``T``: the LoadTables."""
    raw = link.raw_loads()
    f = np.zeros(raw["torque"].shape[0])
    if _G_ROLLER in groups:
        f += _rail(raw, L, li, T)
    if _G_GROUND in groups:
        f += _ground(raw, L, li)
    f += _bearings(raw, L, li, groups, T)
    if _G_INERTIA in groups:
        f += raw["inertia"] @ np.array([L["ax"][li], L["ay"][li], L["alpha"][li]])
    if _G_CENTRIFUGAL in groups:
        f += raw["centrifugal"] * L["omega2"][li]
    if _G_GRAVITY in groups:
        f += raw["gravity"] @ np.array([L["gx"][li], L["gy"][li]])
    return f


def displacement_field(link, f: np.ndarray, modal: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """(3 n_s,) displacement (m, mean axes) of nodal forces f: the inertia-relief static solution,
    plus, given the modal state (q, p) of the retained modes, their dynamic part
    Phi (q - p / omega^2) (mode acceleration)."""
    u = link.static_displacement(f)
    if modal is not None:
        q, p = modal
        u = u + link.modes @ (q - p / link.omega**2)
    return u
