# When does a stone make the static analysis unsafe? (track-twin sweep
# config/sweeps/stone_size_and_ground_stiffness.yaml --out runs/stone_sweep --keep-bags, then
# track-twin envelope on the kept bags; docs/envelope_scenarios.md "Stone size and ground stiffness").
# The 100 mm stone scenario with the stone's size and the soil's contact stiffness (the grouser
# tips against the ground) varied. The stone itself is as stiff as steel on steel (the roller
# pair's contact law, track_sim/contact.py); the soil sets how far the other tips sink and so how
# much of the link's load the stone carries. The ground damping coefficient is held.
# Keys are <file>.<section>.<key>: suite (config/suite.yaml), vehicle and link (the files it names).

sweep:
  name: {value: stone_size_and_ground_stiffness, unit: "-", source: "assumed: the obstacle-size and contact-stiffness conditions of the paper's question"}
  base: {value: stone_100mm, unit: "-", source: "assumed: config/scenarios/stone_100mm.yaml (its 20 N event kink included)"}
  duration: {value: 7.0, unit: s, source: "derived: the stone scenario's duration: the whole track passes the stone at x = 2.3 m"}

grid:
  vehicle.terrain.stones: {values: [[[2.3, 0.025]], [[2.3, 0.05]], [[2.3, 0.1]]], unit: m, source: "assumed: stones of 50, 100 and 200 mm diameter at x = 2.3 m"}
  vehicle.contact.ground_stiffness: {values: [5.0e5, 1.0e6, 2.0e6], unit: N/m, source: "assumed: half, once and twice the paper's 1e6 N/m per tip (a softer and a harder soil)"}
