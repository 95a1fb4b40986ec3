# A 100 mm stone (a rigid cylinder of radius 50 mm lying on the road) ahead of the track.
description: {value: "100 mm stone (rigid cylinder, radius 50 mm) at x = 2.3 m", unit: "-", source: "assumed: a fist-sized rock on a site road"}
vehicle:
  simulation:
    event_kink: {value: 20.0, unit: N, source: "derived: docs/envelope_scenarios.md: with 20 N the stone's peaks are within 0.6 % of a uniform dt 5e-5 s run (plate overhang root 289.3 against 290.9 MPa), with the vehicle's 500 N 1.9 % low (285.5 MPa); the gaps within 0.1 point either way"}
  terrain:
    stones: {value: [[2.3, 0.05]], unit: m, source: "assumed: 100 mm diameter, ahead of the track's front end (~1.9 m with the shoe)"}
suite:
  sim_node:
    duration: {value: 7.0, unit: s, source: "derived: 1.75 m in the 3 s ramp, then 0.55 m to the stone and the 3.3 m track over it at 1.17 m/s"}
