# The worst steady speed on the flat road: at ~3.2 km/h the links pass the rollers at 5.0 Hz, near
# the chassis pitch resonance on its track (~4.5 Hz with the assumed contact stiffnesses), and every
# link that passes the front roller reaches the rail-top stress the 4.2 km/h run sees only once, in
# its speed ramp (docs/envelope_scenarios.md, "The worst steady speed").
description: {value: "flat hard road, one track revolution at 3.2 km/h: link passing at the chassis pitch resonance", unit: "-", source: "derived: docs/envelope_scenarios.md: steady flat runs at 2.6-4.2 km/h; the largest link stress of the sweep at 3.0 rad/s (79.4 MPa against 52.5 at 4.2 km/h)"}
vehicle:
  drive:
    sprocket_speed: {value: 3.0, unit: rad/s, source: "derived: 3.16 km/h = 0.8775 m/s over 0.2925 m of track per radian; link passing 5.0 Hz (0.175 m pitch)"}
suite:
  sim_node:
    duration: {value: 9.9, unit: s, source: "derived: as the flat scenario's revolution time: 1.5 s of the 3 s ramp's distance + 42 x 0.175 m at 0.8775 m/s = 9.88 s"}
