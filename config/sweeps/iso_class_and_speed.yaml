# When does a rough road make the static analysis unsafe? (track-twin sweep
# config/sweeps/iso_class_and_speed.yaml --out runs/iso_sweep --keep-bags, then track-twin envelope
# on the kept bags; docs/envelope_scenarios.md "Road class and speed").
# The ISO 8608 random road of iso_c_10kmh (seed 1, the same road for every case) at five road
# classes and the two shipped road speeds. Every case ramps the sprocket over the 10 km/h
# scenario's 8 s (a 4 km/h case ramps gently over the same time), so the cases differ only in the
# road's roughness and the speed reached.
# Keys are <file>.<section>.<key>: suite (config/suite.yaml), vehicle and link (the files it names).

sweep:
  name: {value: iso_class_and_speed, unit: "-", source: "assumed: the terrain-class and speed conditions of the paper's question"}
  base: {value: iso_c_10kmh, unit: "-", source: "assumed: config/scenarios/iso_c_10kmh.yaml (its 8 s speed ramp)"}
  duration: {value: 14.0, unit: s, source: "derived: the 10 km/h scenario's duration: 11 m in the ramp, then 6 s at speed"}

grid:
  vehicle.terrain.iso_class: {values: [B, C, D, E, F], unit: "-", source: "literature: ISO 8608:2016 classes B (good) to F (very poor); G_d(n0) = 64e-6 to 16384e-6 m^3, rms 3.6-57 mm over the 0.1-20 m band"}
  vehicle.drive.sprocket_speed: {values: [3.8, 9.5], unit: rad/s, source: "derived: 4 and 10 km/h, the two shipped road speeds (iso_c_4kmh, iso_c_10kmh)"}
