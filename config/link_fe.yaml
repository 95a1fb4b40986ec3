# FE model of one track link (the seed paper's Section 6). Every value: {value, unit, source}.
# The dimensions fixed by the link-frame contract (pitch, pin_y, rail_y, grouser tips, width,
# shoe length, bushing radius, link mass) come from vehicle.yaml's chain section, not from here.
# Geometry (track_fe/mesh.py): shoe plate with three tapered grousers; two offset rails standing on
# it, bushing bosses inboard at the front end, pin bosses outboard at the rear end, cranked web
# with a window; bushing pressed into the front bosses, hollow pin pressed into the rear bosses.
# Lengths in the link's pin-line frame where stated ("above the pin line").

vehicle_config: {value: vehicle.yaml, unit: "-", source: "assumed: the project's vehicle model, same folder"}

material:
  youngs_modulus: {value: 2.06e11, unit: Pa, source: "literature: steel, handbook value 206 GPa (structural codes use 210 GPa; the 2 % changes frequencies by 1 %)"}
  poisson_ratio: {value: 0.3, unit: "-", source: "literature: steel"}
  density: {value: 7850.0, unit: kg/m^3, source: "literature: steel, handbook value"}

geometry:
  pin_radius: {value: 0.0195, unit: m, source: "assumed: 39 mm pin in the 59 mm bushing (10 mm bushing wall), usual for a 171-175 mm pitch chain"}
  pin_bore_radius: {value: 0.010390, unit: m, source: "derived: track_fe.tune solves pin_bore_radius, plate_thickness and rail_width so that the meshed link has chain.link_mass and its CoM midway between the pins, chain.pin_y below the pin line (this one: CoM midway between the pins)"}
  plate_thickness: {value: 0.006634, unit: m, source: "derived: track_fe.tune solves pin_bore_radius, plate_thickness and rail_width so that the meshed link has chain.link_mass and its CoM midway between the pins, chain.pin_y below the pin line (this one: CoM depth; grousers fill the rest to grouser_y)"}
  rail_width: {value: 0.021986, unit: m, source: "derived: track_fe.tune solves pin_bore_radius, plate_thickness and rail_width so that the meshed link has chain.link_mass and its CoM midway between the pins, chain.pin_y below the pin line (this one: mass)"}
  rail_inner_z: {value: 0.055, unit: m, source: "assumed: 110 mm between the bushing-end rails (bushing 2 x (55 + rail width) long)"}
  grouser_tip_width: {value: 0.008, unit: m, source: "assumed: grousers taper from one plate cell (~15 mm) to 8 mm at the tip"}
  window_half_length: {value: 0.0225, unit: m, source: "assumed: 45 mm long lightening window, 20 mm posts to the bosses"}
  window_bottom: {value: -0.025, unit: m, source: "assumed: 20 mm bottom chord above the 90 mm rail's bottom"}
  window_top: {value: 0.022, unit: m, source: "assumed: 23 mm top chord under the running surface"}

mesh:
  boss_cells_per_side: {value: 6, unit: "-", source: "assumed: 24 cells around each bore, 15 mm cells; about the paper's element count (1030)"}
  plate_rows: {value: 1, unit: "-", source: "assumed: one 20-node brick through the plate (quadratic through the thickness)"}
  grouser_rows: {value: 2, unit: "-", source: "assumed: two bricks up the ~30 mm grouser"}
  z_centre_slabs: {value: 1, unit: "-", source: "assumed: one 55 mm slab per side between the bushing-end rails"}
  z_overhang_slabs: {value: 3, unit: "-", source: "assumed: ~38 mm slabs on the 115 mm shoe overhang"}
  intorder: {value: 4, unit: "-", source: "literature: lessons-fe, intorder 4 for 20-node bricks (3x3x3 Gauss, exact S2 mass on affine bricks)"}

modal:
  n_modes: {value: 40, unit: "-", source: "derived: docs/convergence.json: 40 modes (up to 6.3 kHz, above the issue's 5 kHz) give the dynamic correction of 80 modes within 10 % at every monitored point; 20 (4.1 kHz) are 26 % low at the rail top (Hunt-Crossley, dt 2.5e-5 s)"}
  ritz_vectors: {value: 0, unit: "-", source: "derived: test/test_fe_reference.py: 64 (4 blocks) above the 40 modes put a load step within 3.3 % of the full FE, 40 modes alone miss it by 19 %; with 64 the envelope pass gives the shipped 50 mm step's and stone's gaps to 0.01 points of 40 modes (docs/envelope_scenarios.md): none by default; the step sweep's tip-force turns (load steps) need them"}
  ritz_blocks: {value: 4, unit: "-", source: "derived: test/test_fe_reference.py, with ritz_vectors 64"}
  damping_ratio: {value: 0.01, unit: "-", source: "assumed: 1 % modal damping of a bolted steel assembly; the paper is undamped (0); see bench/bench_fe.py for the sensitivity"}
  shift_hz: {value: 10.0, unit: Hz, source: "assumed: numerical shift, far below the first elastic mode"}

loads:
  bearing_directions: {value: 72, unit: "-", source: "assumed: 5 deg steps of the tabulated pin/bore bearing loads"}
  rail_table_step: {value: 0.0025, unit: m, source: "assumed: 2.5 mm steps of the running-surface load table (six per 15 mm element)"}
  rail_crank_blend: {value: 0.01, unit: m, source: "assumed: the cranked rail's 11 mm lateral offsets made over 10 mm of running surface (the mesh steps them at once at x = +-42.5 mm); measured (bench/bench_onset_substep.py --crank-blend): the rail top's dynamic correction is the same for 5, 10 and 20 mm at every table step, and with no blend it grows 4.2x as the table is refined"}
  rail_interpolation: {value: linear, unit: "-", source: "measured: bench/bench_onset_substep.py --rail-interpolation: without the crank blend, cubic weights cut the table dependence of the rail top's D (0.29 -> 0.07 MPa at a 0.625 mm table, dt 2.5e-5 s); with the blend linear is table-independent already"}

monitor:
  elements: {value: "rail_top_mid,rail_bottom_mid,plate_overhang_root", unit: "-", source: "assumed: rail_top_mid is the analogue of the paper's element 361; the shoe overhang root is where shoes crack"}
  sampling: {value: point, unit: "-", source: "measured: bench/bench_fe.py --sensitivity, 1072 vs 3024 elements: point stresses moved 0-7 % (rail top under a roller 4 %), element averages 7-150 % (their volume changes with the mesh); lessons-fe: read stress at fixed points"}

estimator:
  warmup_periods: {value: 3.0, unit: "-", source: "assumed: at least three periods of the lowest retained mode"}
  warmup_decay: {value: 0.01, unit: "-", source: "assumed: start transient down to 1 %"}
  max_gap: {value: 0.05, unit: s, source: "assumed: a longer outage (> ~35 periods of the first mode) restarts the filters"}

# The link as the paper supported it (its Fig. 14, "planar view of the boundary conditions", is lost;
# its text says it shows "the end conditions"): held at its two ends, the joints, for the
# paper-consistent static analysis (inertia neglected) and modal solution of the envelope analysis
# (track_twin.report.envelope). The live estimator stays free-free (the link in the chain has no
# support). Measured on this mesh (first six, Hz): free-free 735, 876, 1028, 1377, 1387, 1472;
# ends_lines 687, 777, 924, 955, 1387, 1388; ends_clamped 794, 799, 973, 973, 1395, 1398; the
# paper 600, 633, 876, 877, 1439, 1727.
supports:
  kind: {value: ends_lines, unit: "-", source: "assumed: the paper's Fig. 14 is lost; its text calls it the end conditions, so the link is held at its two joints; on lines (one line of nodes along z on each joint surface, held in x, y, z) because the paper's joint forces produce stress (Fig. 22), which they cannot where a whole joint surface is held (ends_clamped); see track_fe/supports.py"}

# S-N curve of the fatigue estimate (track-twin fatigue / report), not used by the FE model.
# EN 1993-1-9:2005 (Eurocode 3, Part 1-9: Fatigue), Table 8.1, detail category 160: rolled or
# extruded plain steel without welds or holes, the highest category of the code. Its curve in
# stress ranges: N = 2e6 (160 MPa / ds)^3 down to the constant-amplitude fatigue limit
# ds_D = 0.737 x 160 = 117.9 MPa at N_D = 5e6, then N = 5e6 (ds_D / ds)^5 down to the cut-off
# ds_L = 0.549 x ds_D = 64.8 MPa at N_L = 1e8; smaller ranges do no damage. A forged, quenched and
# tempered boron-steel link (35MnB class) is outside the code's scope and stronger than this curve
# (smooth-specimen fatigue limits of such steels are ~0.4-0.5 of their ~1000+ MPa tensile strength):
# this is a documented, conservative structural-steel stand-in, not a measured curve of the link.
fatigue:
  curve: {value: "EN 1993-1-9 detail category 160", unit: "-", source: "literature: EN 1993-1-9:2005 Table 8.1, detail category 160 (rolled and extruded products, no welds); a conservative stand-in for the forged link"}
  reference_range: {value: 1.6e8, unit: Pa, source: "literature: EN 1993-1-9:2005 7.1(3) and Table 8.1: detail category = Delta sigma_C = 160 MPa at N_C = 2e6"}
  reference_cycles: {value: 2.0e6, unit: "-", source: "literature: EN 1993-1-9:2005 7.1(3), Fig. 7.1: N_C = 2e6"}
  slope: {value: 3.0, unit: "-", source: "literature: EN 1993-1-9:2005 Fig. 7.1: m = 3 for N <= 5e6"}
  knee_cycles: {value: 5.0e6, unit: "-", source: "literature: EN 1993-1-9:2005 Fig. 7.1: constant amplitude fatigue limit Delta sigma_D at N_D = 5e6"}
  slope_2: {value: 5.0, unit: "-", source: "literature: EN 1993-1-9:2005 Fig. 7.1: m = 5 for 5e6 < N <= 1e8"}
  cutoff_cycles: {value: 1.0e8, unit: "-", source: "literature: EN 1993-1-9:2005 Fig. 7.1: cut-off limit Delta sigma_L at N_L = 1e8"}
  compression_factor: {value: 0.6, unit: "-", source: "literature: EN 1993-1-9:2005 7.2.1(2): non-welded details, the compressive part of a stress range may be reduced to 60 %"}
  partial_factor: {value: 1.0, unit: "-", source: "literature: EN 1993-1-9:2005 Table 3.1: gamma_Mf = 1.0 for damage-tolerant design, low consequence of failure (a track link is inspected and replaced)"}
  equivalent_stress: {value: signed_von_mises, unit: "-", source: "assumed: von Mises carrying the sign of the principal stress of largest magnitude, so that a tension-compression reversal counts as one large range (plain von Mises is never negative and would halve it); see track_twin/report/fatigue.py"}
