# When does a step make the static analysis unsafe, and how does the rollers' contact stiffness
# change it? (track-twin sweep config/sweeps/step_height_and_roller_stiffness.yaml
# --out runs/step_sweep --keep-bags, then track-twin envelope on the kept bags;
# docs/envelope_scenarios.md "Step height and roller stiffness").
# The step scenario (down at x = 2 m, up at x = 6 m) with the step's height and the roller/idler
# contact stiffness varied. A stiffer roller contact loads a link faster (the contact's own
# frequency rises with sqrt(k)); the roller damping coefficient is held.
# Keys are <file>.<section>.<key>: suite (config/suite.yaml), vehicle and link (the files it names).

sweep:
  name: {value: step_height_and_roller_stiffness, unit: "-", source: "assumed: the obstacle-size and contact-stiffness conditions of the paper's question"}
  base: {value: step_50mm, unit: "-", source: "assumed: config/scenarios/step_50mm.yaml"}
  duration: {value: 11.0, unit: s, source: "derived: the step scenario's duration: the whole track down and back up"}

grid:
  vehicle.terrain.steps: {values: [[[2.0, -0.025], [6.0, 0.025]], [[2.0, -0.05], [6.0, 0.05]], [[2.0, -0.1], [6.0, 0.1]]], unit: m, source: "assumed: steps of 25, 50 and 100 mm, down then up (the 85 mm grousers below the pin line: a 100 mm step is deeper than a grouser)"}
  vehicle.contact.roller_stiffness: {values: [1.25e7, 2.5e7, 5.0e7, 1.0e8], unit: N/m, source: "assumed: half to four times the paper's 2.5e7 N/m (a rubber-lined to a hardened steel roller)"}
