"""Schema of ``config/link_fe.yaml``: the FE model of one track link.

The dimensions that the link-frame contract fixes (pitch, pin line, running surface, grouser
tips, width, shoe length, bushing radius, link mass) are *not* repeated here: they are read from
``vehicle.yaml`` (section ``chain``), named by ``vehicle_config`` relative to this file's folder.
This file holds the rest of the link's geometry, the material, the mesh density, the modal model
and the estimator's choices. Loading returns a :class:`track_core.config.Section` tree.
"""

from __future__ import annotations

from pathlib import Path

from track_core.config import Param, Section, load

__all__ = ["LINK_FE_SCHEMA", "load_link_fe_config", "MONITOR_POINTS"]

MONITOR_POINTS = ("rail_top_mid", "rail_bottom_mid", "plate_overhang_root", "grouser_root", "bushing_boss")
"""Named monitored locations (see :mod:`track_fe.link`): ``rail_top_mid`` is the analogue of the
paper's element 361 (rail top surface where the rollers run, mid-span)."""

LINK_FE_SCHEMA = {
    "vehicle_config": Param(str, "-", doc="vehicle.yaml holding the chain dimensions, relative to this file"),
    "material": {
        "youngs_modulus": Param(float, "Pa", gt=1e9, le=1e12),
        "poisson_ratio": Param(float, "-", gt=0.0, lt=0.5),
        "density": Param(float, "kg/m^3", gt=100.0, le=3e4),
    },
    "geometry": {
        "pin_radius": Param(float, "m", gt=0.0, le=0.2, doc="pin outer radius = bushing bore radius"),
        "pin_bore_radius": Param(float, "m", gt=0.0, le=0.2, doc="lubricant bore of the hollow pin"),
        "plate_thickness": Param(float, "m", gt=0.0, le=0.1, doc="shoe plate (grousers below it)"),
        "rail_width": Param(float, "m", gt=0.0, le=0.2, doc="thickness across z of each rail boss and web"),
        "rail_inner_z": Param(float, "m", gt=0.0, le=1.0, doc="|z| of the inner face of the bushing-end bosses"),
        "grouser_tip_width": Param(float, "m", gt=0.0, le=0.1, doc="grouser width at the tip (tapered)"),
        "window_half_length": Param(float, "m", gt=0.0, le=0.2, doc="half length along x of the web window"),
        "window_bottom": Param(float, "m", ge=-0.2, le=0.2, doc="window bottom, above the pin line"),
        "window_top": Param(float, "m", ge=-0.2, le=0.2, doc="window top, above the pin line"),
    },
    "mesh": {
        "boss_cells_per_side": Param(int, "-", ge=6, le=24, doc="cells on each side of a boss square (x6)"),
        "plate_rows": Param(int, "-", ge=1, le=8),
        "grouser_rows": Param(int, "-", ge=1, le=8),
        "z_centre_slabs": Param(int, "-", ge=1, le=16, doc="slabs per side inside the bushing-end rails"),
        "z_overhang_slabs": Param(int, "-", ge=1, le=16, doc="slabs per side on the shoe overhang"),
        "intorder": Param(int, "-", ge=2, le=8, doc="scikit-fem quadrature order"),
    },
    "modal": {
        "n_modes": Param(int, "-", ge=12, le=200, doc="retained elastic modes"),
        "ritz_vectors": Param(int, "-", ge=0, le=256, optional=True, default=0,
                              doc="load-dependent Ritz vectors added above the modes (0: none; track_fe.ritz)"),
        "ritz_blocks": Param(int, "-", ge=1, le=8, optional=True, default=4,
                             doc="Krylov blocks the Ritz vectors are split over"),
        "damping_ratio": Param(float, "-", ge=0.0, lt=1.0, doc="modal damping ratio, every mode"),
        "shift_hz": Param(float, "Hz", gt=0.0, le=100.0,
                          doc="K + (2 pi f)^2 M is factorised (free-free modes, inertia-relief statics)"),
    },
    "loads": {
        "bearing_directions": Param(int, "-", ge=16, le=720, doc="directions tabulated for pin/bore bearing loads"),
        "rail_table_step": Param(float, "m", gt=0.0, le=0.02, doc="spacing of the running-surface load table"),
        "rail_crank_blend": Param(float, "m", ge=0.0, le=0.05, optional=True, default=0.0,
                                  doc="length over which a roller force crossing a crank of the rail (the "
                                      "step of the running surface's lateral range) moves from one side's "
                                      "range to the other's (0: at once; needs rail_table_step <= blend / 4)"),
        "rail_interpolation": Param(str, "-", choices=("linear", "cubic"), optional=True, default="linear",
                                    doc="a roller force between two table points: split linearly onto them, "
                                        "or onto four with C1 cubic (Catmull-Rom) weights; both keep the "
                                        "resultant and the moment exact (track_fe.link_loads.rail_weights)"),
    },
    "monitor": {
        "elements": Param(str, "-", doc=f"comma-separated names from {', '.join(MONITOR_POINTS)}"),
        "sampling": Param(str, "-", choices=("point", "average"),
                          doc="stress at the monitor point (inside the element) or the element's Gauss-point average"),
    },
    "estimator": {
        "warmup_periods": Param(float, "-", ge=0.0, le=1000.0,
                                doc="minimum warm-up, in periods of the lowest retained mode"),
        "warmup_decay": Param(float, "-", gt=0.0, lt=1.0,
                              doc="warm-up ends when the start transient has decayed to this fraction"),
        "max_gap": Param(float, "s", gt=0.0, le=10.0,
                         doc="a longer gap in the input restarts the filters instead of bridging it"),
    },
    # the paper-consistent reference conditions of the envelope analysis (track_fe.supports);
    # read by the analysis only, not by the live (free-free) model
    "supports": {
        "kind": Param(str, "-", choices=("ends_lines", "ends_clamped"),
                      doc="supports of the paper's Fig. 14 as inferred (see track_fe.supports)"),
    },
    # the S-N curve and counting choices of the fatigue estimate (track_fe.fatigue);
    # read by the report only, not by the FE model
    "fatigue": {
        "curve": Param(str, "-", doc="name of the S-N curve, printed with the results"),
        "reference_range": Param(float, "Pa", gt=1e6, le=1e10,
                                 doc="stress range Delta sigma_C at reference_cycles (detail category)"),
        "reference_cycles": Param(float, "-", gt=1.0, le=1e12, doc="N_C of reference_range"),
        "slope": Param(float, "-", gt=1.0, le=50.0,
                       doc="m1: N = N_C (Delta sigma_C / Delta sigma)^m1 up to knee_cycles"),
        "knee_cycles": Param(float, "-", gt=1.0, le=1e12,
                             doc="N_D: constant-amplitude fatigue limit; slope_2 applies beyond it"),
        "slope_2": Param(float, "-", gt=1.0, le=50.0, doc="m2 between knee_cycles and cutoff_cycles"),
        "cutoff_cycles": Param(float, "-", gt=1.0, le=1e14,
                               doc="N_L: ranges below the range at N_L do no damage"),
        "compression_factor": Param(float, "-", ge=0.0, le=1.0,
                                    doc="weight of the compressive part of a stress range (non-welded details)"),
        "partial_factor": Param(float, "-", ge=1.0, le=3.0,
                                doc="gamma_Mf: stress ranges are multiplied by it before entering the curve"),
        "equivalent_stress": Param(str, "-", choices=("signed_von_mises", "von_mises", "sxx"),
                                   doc="the stress history counted (see track_fe.fatigue)"),
    },
}


def _checks() -> tuple:
    def monitor_names(c: Section):
        names = [n.strip() for n in c.monitor.elements.split(",") if n.strip()]
        bad = [n for n in names if n not in MONITOR_POINTS]
        if not names:
            return ("monitor.elements", "name at least one monitored element")
        if bad:
            return ("monitor.elements", f"unknown name(s) {bad}; known: {', '.join(MONITOR_POINTS)}")
        return None

    def boss_cells(c: Section):
        if c.mesh.boss_cells_per_side % 6:
            return ("mesh.boss_cells_per_side", "must be a multiple of 6 (two rows per chord and window)")
        return None

    def window(c: Section):
        if not c.geometry.window_bottom < c.geometry.window_top:
            return ("geometry.window_top", "window_top must lie above window_bottom")
        return None

    def sn_curve(c: Section):
        f = c.fatigue
        if not f.reference_cycles < f.knee_cycles < f.cutoff_cycles:
            return ("fatigue.knee_cycles", "need reference_cycles < knee_cycles < cutoff_cycles")
        return None

    def crank_blend(c: Section):
        b, h = c.loads.rail_crank_blend, c.loads.rail_table_step
        if 0.0 < b < 4 * h * (1 - 1e-9):
            return ("loads.rail_crank_blend", f"{b * 1e3:g} mm is not resolved by rail_table_step {h * 1e3:g} mm "
                                              "(needs rail_table_step <= blend / 4)")
        return None

    return (monitor_names, boss_cells, window, sn_curve, crank_blend)


def load_link_fe_config(path: str | Path) -> tuple[Section, str]:
    """Load and validate ``link_fe.yaml``. Returns (config, sha256 of the file)."""
    return load(path, LINK_FE_SCHEMA, _checks())
