"""Match the meshed link to vehicle.yaml through its geometry (not its density).

Three dimensions of ``link_fe.yaml`` are *derived*: ``pin_bore_radius`` (the hollow pin's
lubricant bore) puts the centre of mass midway between the pins, ``plate_thickness`` puts it
``chain.pin_y`` below the pin line, ``rail_width`` makes the mass ``chain.link_mass``. This module
solves for them on the mesh itself (Newton on the three mass properties) and prints the YAML
lines; run it after changing the chain in vehicle.yaml or the assumed link dimensions:

    .venv/bin/python -m track_fe.tune [config/link_fe.yaml]

``test/test_fe_link.py`` checks that the committed values still satisfy the contract.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from track_fe.config import load_link_fe_config
from track_fe.mesh import build_link_mesh, geometry_from_config
from track_fe.solid import mass_properties
from track_sim.config import load_vehicle_config

TUNED = ("pin_bore_radius", "plate_thickness", "rail_width")


def residual(fe, chain, values: np.ndarray) -> np.ndarray:
    """(CoM x mm, CoM y + pin_y mm, mass - link_mass in kg x 10) of the pin-frame mesh."""
    g = geometry_from_config(fe, chain, **dict(zip(TUNED, values)))
    m = build_link_mesh(g)
    props = mass_properties(m.nodes, m.hexes, fe.material.density)
    com = props["com"]
    return np.array([com[0] * 1e3, (com[1] + chain.pin_y) * 1e3, (props["mass"] - chain.link_mass) * 10.0])


def solve(fe, chain, tol: float = 1e-6, max_iter: int = 20) -> dict[str, float]:
    """Newton iteration (finite-difference Jacobian) from the values in ``fe``."""
    x = np.array([getattr(fe.geometry, k) for k in TUNED], dtype=float)
    for _ in range(max_iter):
        r = residual(fe, chain, x)
        if np.max(np.abs(r)) < tol:
            break
        J = np.empty((3, 3))
        for j in range(3):
            dx = np.zeros(3)
            dx[j] = 1e-5
            J[:, j] = (residual(fe, chain, x + dx) - r) / 1e-5
        x = x - np.linalg.solve(J, r)
    else:  # pragma: no cover
        raise RuntimeError(f"link geometry did not converge: residual {r}")
    return dict(zip(TUNED, (float(v) for v in x)))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    path = Path(args[0]) if args else Path(__file__).resolve().parent.parent / "config" / "link_fe.yaml"
    fe, _ = load_link_fe_config(path)
    chain = load_vehicle_config(path.parent / fe.vehicle_config)[0].chain
    for k, v in solve(fe, chain).items():
        print(f"  {k}: {{value: {v:.6f}, unit: m, ...}}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
