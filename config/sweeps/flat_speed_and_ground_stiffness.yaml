# Where is the chassis pitch resonance, and how does the soil's stiffness move it? (track-twin sweep
# config/sweeps/flat_speed_and_ground_stiffness.yaml --out runs/pitch_sweep --keep-bags; pitch,
# roller forces and link stresses after the speed ramp read from the kept bags:
# docs/envelope_scenarios.md "The worst steady speed"). Steady runs on the flat road near the worst
# speed the first sweep found (3.2 km/h, link passing 5.0 Hz), with the soil's contact stiffness
# (per grouser tip) at half, once and twice the paper's 1e6 N/m; the ground damping is held.
# Keys are <file>.<section>.<key>: suite (config/suite.yaml), vehicle and link (the files it names).

sweep:
  name: {value: flat_speed_and_ground_stiffness, unit: "-", source: "assumed: the contact-stiffness condition of the pitch resonance"}
  base: {value: flat_3kmh, unit: "-", source: "assumed: config/scenarios/flat_3kmh.yaml (the flat road, the 3 s speed ramp)"}
  duration: {value: 9.0, unit: s, source: "assumed: the 3 s ramp, 1 s to settle to speed, 5 s steady (25 link passings at 5 Hz)"}

grid:
  vehicle.drive.sprocket_speed: {values: [2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0, 4.25], unit: rad/s, source: "assumed: 2.1-4.5 km/h, link passing 3.3-7.1 Hz, around the resonance on each soil"}
  vehicle.contact.ground_stiffness: {values: [5.0e5, 1.0e6, 2.0e6], unit: N/m, source: "assumed: half, once and twice the paper's 1e6 N/m per tip (a softer and a harder soil)"}
