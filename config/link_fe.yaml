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
  n_modes: {value: 20, unit: "-", source: "assumed: at least 12 (issue 4); 20 reach ~3.6 kHz, the rest enters through the mode-acceleration static term"}
  damping_ratio: {value: 0.01, unit: "-", source: "assumed: 1 % modal damping of a bolted steel assembly; the paper is undamped (0); see bench/bench_fe.py for the sensitivity"}
  shift_hz: {value: 10.0, unit: Hz, source: "assumed: numerical shift, far below the first elastic mode"}

loads:
  bearing_directions: {value: 72, unit: "-", source: "assumed: 5 deg steps of the tabulated pin/bore bearing loads"}
  rail_table_step: {value: 0.0025, unit: m, source: "assumed: 2.5 mm steps of the running-surface load table (six per 15 mm element)"}

monitor:
  elements: {value: "rail_top_mid,rail_bottom_mid,plate_overhang_root", unit: "-", source: "assumed: rail_top_mid is the analogue of the paper's element 361; the shoe overhang root is where shoes crack"}
  sampling: {value: point, unit: "-", source: "measured: bench/bench_fe.py --sensitivity, 1072 vs 3024 elements: point stresses moved 0-7 % (rail top under a roller 4 %), element averages 7-150 % (their volume changes with the mesh); lessons-fe: read stress at fixed points"}

estimator:
  warmup_periods: {value: 3.0, unit: "-", source: "assumed: at least three periods of the lowest retained mode"}
  warmup_decay: {value: 0.01, unit: "-", source: "assumed: start transient down to 1 %"}
  max_gap: {value: 0.05, unit: s, source: "assumed: a longer outage (> ~35 periods of the first mode) restarts the filters"}
