# Planar 54-body model of one side of a tracked excavator (the seed paper's Figure 1b).
# Every value: {value, unit, source}. source is `seed` where the paper gives the value, otherwise
# `assumed: <reason>` (the paper does not give it) or `derived: <from what>`.
# Frames: see track_sim/config.py (ground x forward, y up; chassis frame at the chassis centre of
# mass; link frame at the link centre of mass, x along the pitch line, y towards the wheels).
# Body numbers: 1 ground, 2 chassis, 3 sprocket, 4 idler, 5-11 lower rollers, 12 upper roller,
# 13-54 track links. Sprocket at the rear, idler at the front, travel forward (+x): a link goes
# sprocket -> upper span -> idler -> ground -> sprocket, as link 13 does in the paper.

simulation:
  dt: {value: 4.0e-4, unit: s, source: "derived: dt study (bench/bench_sim.py --dt-study): peak roller force on link 13 within 0.002 % of dt/2 and dt/4, contact/joint forces and rms link angular acceleration within 0.6 %; 6e-4 is the first dt where the angular acceleration drifts (4 %)"}
  gravity: {value: 9.81, unit: m/s^2, source: "assumed: standard gravity"}
  settle_time: {value: 2.5, unit: s, source: "assumed: after the 3 mm drop the upper span's 5-6 Hz string mode rings the ground force +-0.5 % at 1.5 s, +-0.03 % at 2.5 s (measured here)"}
  drop_height: {value: 0.003, unit: m, source: "assumed: grouser tips 3 mm above the ground at assembly (lessons-sim)"}
  pin_damping: {value: 20.0, unit: N m s/rad, source: "assumed: damps the upper span's 4-8 Hz string mode; 100 chattered (lessons-sim)"}
  max_penetration: {value: 0.05, unit: m, source: "assumed: 50 mm is ~80x the static roller penetration; deeper means the step diverged"}
  max_speed: {value: 50.0, unit: m/s, source: "assumed: 40x the track speed; faster means the step diverged"}
  projection_tolerance: {value: 1.0e-12, unit: m, source: "assumed: 1e4 x below the required pin gap 1e-8 m; one or two Newton iterations reach it"}
  projection_iterations: {value: 10, unit: "-", source: "assumed: the quasi-Newton projection gains ~3 digits per iteration; 10 unconverged means divergence"}
  event_substeps: {value: 8, unit: "-", source: "derived: docs/convergence.json: dt 4e-4 s with 8 sub-steps at events (kink 500 N) gives the dynamic correction of a uniform dt 5e-5 s run to 0.3 % and within 10 % of dt 2.5e-5 s at every monitored point (Hunt-Crossley, 40 modes), for ~2x the steps of the plain run instead of 8x; 1 = off"}
  event_kink: {value: 500.0, unit: N, source: "derived: bench/bench_onset_substep.py: 250 N gives the same dynamic correction to the printed digit, 2000 N misses the plate overhang root's on the flat revolution; the 100 mm stone needs 20 N for its converged gap (docs/envelope_scenarios.md), at 2.2x the simulation cost"}
  event_onset_force: {value: 100.0, unit: N, source: "derived: bench/bench_onset_substep.py --substeps 8 --kink 500 --onset 0,50,100,200,500: the flat revolution's dynamic correction is the same to the printed digit for every threshold (2 659 steps redone at 0, 1 191 at 100 N); the 50 mm step scenario against uniform dt 5e-5 s (peak roller force 91.0 kN, rail bottom 28.41 MPa): 91.0 kN / 28.44 MPa at 50 and 100 N, 93.4 kN at 200 N, 94.7 kN / 30.89 MPa at 500 N (docs/envelope_scenarios.md)"}

drive:
  sprocket_speed: {value: 4.0, unit: rad/s, source: "assumed: 1.17 m/s = 4.2 km/h, an excavator's high travel speed range (paper does not give speed)"}
  ramp_time: {value: 3.0, unit: s, source: "assumed: cosine ramp, peak 0.62 m/s^2 of travel: within the friction budget mu g = 0.98 m/s^2 less the drawbar (a 1 s ramp needs 1.8 m/s^2 and the track slipped 0.2-0.7 m/s)"}
  max_acceleration: {value: 2.0, unit: rad/s^2, source: "assumed: 0.59 m/s^2 of travel, ~70 % of what mu = 0.1 ground friction can give the vehicle (0.84 m/s^2 with the drawbar); about the cosine ramp's peak"}
  drawbar_force: {value: 1500.0, unit: N, source: "assumed: rolling resistance ~1.4 % of the side's weight (hard flat road); with the paper's mu = 0.1 the friction budget is only ~10.5 kN: 5 kN made the track creep 3 % (speed ratio 0.957)"}
  drawbar_speed_scale: {value: 0.2, unit: rad/s, source: "assumed: regularises the drawbar sign; 5 % of the drive speed, full force above ~1 rad/s"}
  profile: {value: [], unit: "s, rad/s", source: "assumed: none; the single cosine ramp of ramp_time to sprocket_speed (scenarios give [duration, speed] segments: ramp, hold, stop, reverse)"}

# External load on the chassis beyond the drawbar (a digging reaction, a towed load), chassis frame.
chassis_load:
  point: {value: [0.0, 0.0], unit: m, source: "assumed: at the chassis centre of mass"}
  profile: {value: [], unit: "s, N, N", source: "assumed: none on a plain travel run ([time after settling, fx, fy] rows, linear between them)"}

# The ground (track_sim/terrain.py): a base profile (flat, csv, iso8608) plus discrete obstacles.
# The vehicle is assembled and settled on level ground at y = 0: obstacles lie ahead of it.
terrain:
  kind: {value: flat, unit: "-", source: "seed: the paper's hard, flat ground"}
  csv_file: {value: "", unit: "-", source: "assumed: unused with kind flat"}
  iso_class: {value: C, unit: "-", source: "assumed: ISO 8608 class C, an average road; used with kind iso8608"}
  iso_seed: {value: 1, unit: "-", source: "assumed: any fixed seed makes the random road reproducible"}
  iso_wavelengths: {value: [0.1, 20.0], unit: m, source: "assumed: ISO 8608 covers 0.01-10 cycle/m; below 0.1 m the 0.2 m shoe bridges the road, above 20 m it is a slope over the 3 m track"}
  iso_length: {value: 60.0, unit: m, source: "assumed: longer than any run here (10 km/h x 20 s)"}
  start: {value: 3.0, unit: m, source: "assumed: the random road begins 3 m ahead (the track's front end is at ~1.6 m)"}
  spacing: {value: 0.005, unit: m, source: "assumed: 5 mm, 20 samples per shortest wavelength and 1/13 of the grouser spacing"}
  steps: {value: [], unit: m, source: "seed: none on the paper's flat road"}
  bumps: {value: [], unit: m, source: "seed: none on the paper's flat road"}
  stones: {value: [], unit: m, source: "seed: none on the paper's flat road"}

chassis:
  mass: {value: 9500.0, unit: kg, source: "assumed: half of a ~21 t excavator less its track chain and wheels (modelled per side)"}
  inertia: {value: 11000.0, unit: kg m^2, source: "assumed: m (3.5^2 + 1.2^2) / 12, a 3.5 m x 1.2 m block about its centre"}

chain:
  links: {value: 42, unit: "-", source: seed}
  pitch: {value: 0.175, unit: m, source: seed}
  link_mass: {value: 18.7, unit: kg, source: seed}
  link_inertia: {value: 0.1088, unit: kg m^2, source: "derived: J_zz about the CoM of the FE link mesh (track_fe LinkModel.planar_inertia from config/link_fe.yaml: 0.10884; was assumed 0.09 before the mesh existed)"}
  width: {value: 0.5, unit: m, source: seed}
  shoe_length: {value: 0.1989, unit: m, source: seed}
  pin_y: {value: 0.030, unit: m, source: "assumed: centre of mass ~30 mm below the pin line (shoe plate and grousers below it); to be derived from the FE mesh"}
  bushing_radius: {value: 0.0295, unit: m, source: "assumed: 59 mm bushing, usual for a 171-175 mm pitch chain"}
  rail_y: {value: 0.075, unit: m, source: "assumed: running surface 45 mm above the pin line (link rail height ~100 mm)"}
  rail_half_length: {value: 0.085, unit: m, source: "assumed: flat running surface over nearly the whole pitch"}
  rail_end_radius: {value: 0.008, unit: m, source: "assumed: the tread ends of a forged link are rounded, ~8 mm; a sharp end (0) is a point that a wheel falls off, a force jump at every roller passage"}
  grouser_x: {value: [-0.065, 0.0, 0.065], unit: m, source: "assumed: triple grouser evenly on the 198.9 mm plate (paper's Figure 12 shows three contact points)"}
  grouser_y: {value: -0.055, unit: m, source: "assumed: grouser tips 85 mm below the pin line (plate under the rails, 25 mm grousers)"}
  plate_y: {value: -0.02163, unit: m, source: "derived: the underside of the FE link's shoe plate (config/link_fe.yaml: plate_thickness 6.634 mm under the rails' bottom, 45 mm below the pin line; test/test_fe_link.py checks it), 33.4 mm above the grouser tips: ground that rises more than that above the tip line between two grousers touches the plate"}

sprocket:
  teeth: {value: 21, unit: "-", source: seed}
  pitch_diameter: {value: 0.594, unit: m, source: seed}
  tooth_pitch: {value: 0.0875, unit: m, source: seed}
  position: {value: [-1.40, -0.40], unit: m, source: "assumed: rear drive, 1.4 m behind the chassis centre of mass"}
  mass: {value: 150.0, unit: kg, source: "assumed: cast sprocket with hub of ~0.6 m"}
  inertia: {value: 7.0, unit: kg m^2, source: "assumed: m r^2 / 2 with r = 0.3 m"}
  flank_angle: {value: 20.0, unit: deg, source: "assumed: a 20 deg, 40 mm flank never skipped in lessons-sim"}
  flank_height: {value: 0.040, unit: m, source: "assumed: see flank_angle"}
  seat_clearance: {value: 0.001, unit: m, source: "assumed: 1 mm between each flank and a seated bushing (the seat touches a bushing at the seat radius)"}
  tip_radius: {value: 0.005, unit: m, source: "assumed: tooth tips rounded with 5 mm (a sharp tip, 0, is a point contact)"}

idler:
  position: {value: [1.34, -0.40], unit: m, source: "assumed: front idler level with the sprocket; x is solved for exact chain closure"}
  radius: {value: 0.24, unit: m, source: "assumed: 480 mm tread diameter"}
  mass: {value: 120.0, unit: kg, source: "assumed: cast idler"}
  inertia: {value: 4.0, unit: kg m^2, source: "assumed: ~m r^2 / 2"}
  pretension_offset: {value: 0.0, unit: m, source: "assumed: exact closure; a pinned idler at closure already carries ~13 kN (lessons-sim)"}
  mount: {value: pinned, unit: "-", source: "seed: the paper pins the idler to the chassis (54 DOF); tensioner: on a recoil spring along the sprocket-idler line (55 DOF)"}
  tensioner_stiffness: {value: 1.0e6, unit: N/m, source: "assumed: 1 kN per mm, a fifth of the chain's ~5 kN per mm of idler position (lessons-sim): the preload, not the closure, sets the tension, and the idler stays within mm (a constant-force tensioner wandered ~90 mm, lessons-sim)"}
  tensioner_preload: {value: 2.0e4, unit: N, source: "assumed: ~10 kN in each span at rest (level spans: the spring carries both), the pretension lessons-sim set, below the ~13 kN of a pinned idler at closure"}
  tensioner_damping: {value: 1.4e4, unit: N s/m, source: "assumed: ~1/4 of critical for the 120 kg idler on spring + chain (2 sqrt(6e6 N/m x 120 kg) = 54 kN s/m)"}

lower_rollers:
  x: {value: [-1.0, -0.675, -0.35, -0.025, 0.30, 0.625, 0.95], unit: m, source: "assumed: seven rollers evenly between sprocket and idler, 325 mm apart"}
  y: {value: -0.575, unit: m, source: "assumed: 8 mm below the sprocket-idler bottom tangent, so they carry the span"}
  radius: {value: 0.085, unit: m, source: "assumed: 170 mm tread diameter"}
  mass: {value: 25.0, unit: kg, source: "assumed: small track roller"}
  inertia: {value: 0.1, unit: kg m^2, source: "assumed: ~m r^2 / 2 with hub"}

upper_roller:
  position: {value: [0.0, -0.20], unit: m, source: "assumed: mid-span, lifts the upper span ~8 mm above the sprocket-idler top tangent"}
  radius: {value: 0.06, unit: m, source: "assumed: 120 mm carrier roller"}
  mass: {value: 10.0, unit: kg, source: "assumed: carrier roller"}
  inertia: {value: 0.02, unit: kg m^2, source: "assumed: ~m r^2 / 2"}

contact:
  law: {value: hunt_crossley, unit: "-", source: "derived: docs/convergence.json: with the paper's linear law F = k delta + c delta' (eq. 1, selectable: linear) the force jumps by c delta' at contact onset and the dynamic correction does not converge even at dt 2.5e-5 s; with Hunt-Crossley (damping proportional to penetration) it does"}
  sprocket_damping_depth: {value: 7.0e-4, unit: m, source: "measured: median sprocket penetration while driving the default vehicle, 0.72 mm (linear law, 8 s): there Hunt-Crossley damping equals the paper's c"}
  roller_damping_depth: {value: 5.0e-4, unit: m, source: "measured: roller/idler penetration while driving, median 0.33 mm, 90th percentile 0.80 mm (linear law, 8 s)"}
  ground_damping_depth: {value: 3.0e-3, unit: m, source: "measured: grouser-tip penetration while driving, median 2.9 mm (linear law, 8 s)"}
  sprocket_stiffness: {value: 5.0e6, unit: N/m, source: seed}
  sprocket_damping: {value: 1.34e4, unit: N s/m, source: "seed: text reads '1.34 x 10~' (exponent lost); read as 1.34e4, damping ratio ~0.7 for one link on 5e6 N/m"}
  roller_stiffness: {value: 2.5e7, unit: N/m, source: seed}
  roller_damping: {value: 1.52e4, unit: N s/m, source: seed}
  ground_stiffness: {value: 1.0e6, unit: N/m, source: seed}
  ground_damping: {value: 6.1e3, unit: N s/m, source: "seed: text reads '6.1 x 101' (exponent garbled); read as 6.1e3: 6.1e1 would leave a link on the ground almost undamped (ratio 0.01)"}
  friction: {value: 0.1, unit: "-", source: seed}
  friction_slip_speed: {value: 0.03, unit: m/s, source: "assumed: regularised Coulomb mu v / sqrt(v^2 + eps^2); its slope mu N / eps is an explicitly integrated damper: eps = 0.01 chattered at 775 Hz at dt = 4e-4 (0.15 % weight error at rest); from 0.02 on dt 1e-4..4e-4 agree; drive creep unchanged (set by chordal dither)"}
  search_margin: {value: 0.01, unit: m, source: "assumed: contact candidates within 10 mm of a bounding circle get the exact test (a link moves < 1 mm per step)"}
