# Parameters of the ROS 2 suite (track-twin up, the nodes, the recorder). Same {value, unit,
# source} form as vehicle.yaml. Each node declares its section's keys as ROS parameters with
# these defaults, so `--ros-args -p key:=value` overrides them (checked against the schema in
# track_twin/params.py).

sim_node:
  vehicle_config: {value: vehicle.yaml, unit: "-", source: "assumed: the embedded default vehicle"}
  publish_rate_hz: {value: 250.0, unit: Hz, source: "measured (bench/bench_suite.py accuracy, bench/bench_soak.py): every 10th step at dt 4e-4 s; peak von Mises of link 13 -1.46 % off the every-step result at 250 and at 500 Hz (125 Hz: -4.9 %, over the 3 % bound), and at 500 Hz the live suite saturated the 2 cores (state->stress p99 15-190 ms) where at 250 Hz it keeps p99 at 3-4 ms"}
  real_time_factor: {value: 1.0, unit: "-", source: "assumed: a digital twin runs beside other ROS tools at wall-clock pace"}
  duration: {value: 0.0, unit: s, source: "assumed: run until stopped"}
  markers_rate_hz: {value: 10.0, unit: Hz, source: "assumed: enough for a viewer, cheap"}
  joint_states: {value: true, unit: "-", source: "assumed: standard robot-state consumers expect it"}
  tf_rate_hz: {value: 50.0, unit: Hz, source: "measured (bench/bench_tf.py, 2-core VM at load 8-10): a /tf of 53 transforms costs the sim node 0.19-0.39 ms (encode + publish) and the recorder ~0.6 ms with its per-message cost, 1.7 KB of bag; every 5th sample (50 Hz) is 0.9-2 % + 3 % of a core and 86 KB/s, above the 30 frames/s rviz2 draws (tf2 interpolates between stamps); every sample (250 Hz) would be 5-10 % + 14-16 % and 430 KB/s"}
  max_chassis_force: {value: 1.0e6, unit: N, source: "assumed: ~10x the weight of the modelled side (~10.5 t, ~0.1 MN); a larger /track/chassis_wrench force is a unit or scale error of the sender, not a load"}
  max_chassis_torque: {value: 5.0e6, unit: N m, source: "assumed: the force limit at ~5 m, about the length of the track"}
  realtime_priority: {value: 0, unit: "-", source: "measured (bench/bench_soak.py --duration 60 --window 10, 2-core AMD EPYC VM, real time, 42 links, recorder on): with the simulation at SCHED_RR 10 and the stress node at 20, state->stress p99 4.0-5.5 ms per 10 s window while the host was quiet (both normal: 12-70 ms); but once the host was short of CPU the two real-time processes starved the recorder for seconds and the bag lost 71-603 samples per reliable topic in 60 s; so off by default: set it only where the machine has a core to spare beyond the suite's ~1.6"}

stress_node:
  link_config: {value: link_fe.yaml, unit: "-", source: "assumed: the embedded default link"}
  monitored_links: {value: all, unit: "-", source: "assumed: a digital twin watches every link by default"}
  quasi_static: {value: false, unit: "-", source: "assumed: the static analysis is a comparison, off live"}
  realtime_priority: {value: 0, unit: "-", source: "measured: see sim_node.realtime_priority (off by default for the same reason); when used, set it above the simulation's (20 over 10), so a block of loads is filtered as soon as it arrives"}

recorder:
  topics: {value: all, unit: "-", source: "assumed: record everything the suite publishes"}
  nice: {value: 10, unit: "-", source: "measured: bench/bench_soak.py --duration 60 --window 10 (2-core AMD EPYC VM, real time, 42 links): the recorder's threads at nice 10 gave state->stress p99 of 7-61 ms per window against 14-184 ms at 0, nothing lost; with a busy loop beside it (machine overloaded, latency 0.5-1.6 s) the bag still lost nothing (reliable topics, 1000-deep queues)"}
  compression: {value: lz4, unit: "-", source: "measured (1 MiB chunks of a simulate bag, this VM): zstd level 3 (the mcap library's) 5.9 ms per chunk at ratio 1.32, lz4 0.87 ms at 1.22 (bag 8 % larger); the recorder compresses ~16 chunks/s live, so lz4 frees ~0.08 of a core"}

launcher:
  discovery_timeout: {value: 180.0, unit: s, source: "measured: DDS discovery takes 0.1-2 s here, but the first run after a fresh clone compiles the numba kernels in the stress and sim nodes before they subscribe; under load that took over 30 s (fresh-clone demo failed at 30 s)"}
  peer_check: {value: 5.0, unit: s, source: "measured: a new process sees another's nodes and endpoints 2.9 s after it joins (localhost discovery, 5 tries, this 2-core VM); the other twin's simulation reports on /diagnostics every 1 s"}
  shutdown_timeout: {value: 10.0, unit: s, source: "assumed: a node finalises within seconds"}
  restart: {value: never, unit: "-", source: "assumed: a crash should be seen, not hidden"}
  max_restarts: {value: 3, unit: "-", source: "assumed: bounded restarts with --restart on-failure"}

diagnostics:
  period: {value: 1.0, unit: s, source: "assumed: the usual 1 Hz of diagnostic_updater"}

dashboard:
  host: {value: 127.0.0.1, unit: "-", source: "assumed: loopback only; pass --host to expose the dashboard on purpose"}
  port: {value: 8080, unit: "-", source: "assumed: a usual local web port"}
  foxglove_port: {value: 8765, unit: "-", source: "assumed: the Foxglove WebSocket default port"}
  frame_rate_hz: {value: 25.0, unit: Hz, source: "assumed: smooth to the eye, ~40x fewer frames than 1 kHz input"}
  history_bin: {value: 0.01, unit: s, source: "assumed: 100 points/s in the plot; min and max kept per bin, so no peak is lost"}
  history_window: {value: 30.0, unit: s, source: "assumed: a few track revolutions at high travel speed (~6 s each)"}
  stale_after: {value: 2.0, unit: s, source: "assumed: 1000x the 2 ms state period; long enough to ride out a GC pause"}
  alarm_fraction: {value: 0.5, unit: "-", source: "assumed: alarm at half of yield, a usual safety factor of 2 for steel structures"}
  yield_strength: {value: 6.0e8, unit: Pa, source: "assumed: quenched and tempered boron steel of forged track links (35MnB class, ~600 MPa and up); the paper gives no strength"}
  alarm_hold: {value: 3.0, unit: s, source: "assumed: a 1 ms spike stays readable on a 25 Hz page"}
