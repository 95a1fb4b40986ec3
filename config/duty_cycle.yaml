# Duty cycle: fractions of operating time per scenario, for `track-twin fatigue NAME=BAG ... --duty`.
# The names are the labels given to the bags on the command line (the shipped scenarios' names).
fractions:
  flat: {value: 0.20, unit: "-", source: "assumed: travel on firm ground between digging sites"}
  flat_3kmh: {value: 0.10, unit: "-", source: "assumed: the same ground at 3.2 km/h, the worst steady speed of docs/envelope_scenarios.md (a third of the firm-ground travel)"}
  step_50mm: {value: 0.05, unit: "-", source: "assumed: kerbs and ruts, a few minutes per hour"}
  stone_100mm: {value: 0.05, unit: "-", source: "assumed: stones on a construction site"}
  iso_c_4kmh: {value: 0.30, unit: "-", source: "assumed: site tracks of ISO 8608 class C at working speed"}
  iso_c_10kmh: {value: 0.05, unit: "-", source: "assumed: the same tracks at transport speed"}
  reverse: {value: 0.15, unit: "-", source: "assumed: repositioning while digging"}
  drawbar: {value: 0.05, unit: "-", source: "assumed: pushing and pulling near the friction limit"}
  top_speed: {value: 0.05, unit: "-", source: "assumed: transport at the top travel speed"}
