"""track_sim: planar multibody dynamics of the tracked vehicle (the paper, sections 2-5). No rclpy.

    from track_sim import Vehicle, Simulator, SimulationDiverged, Snapshot
    veh = Vehicle.from_yaml("config/vehicle.yaml")
    sim = Simulator(veh)
    for snap in sim.run(duration=4.0, every=10, settle=True):
        snap.bodies["x"], snap.contacts["fy"], snap.joints["fx_local"], ...

Modules, one idea each: ``assembly`` (exact wrap, closure), ``model`` (flat arrays, parameter
layout), ``joints`` (constraints, Jacobian), ``banded`` (structured solve), ``contact`` (sprocket
teeth, treads, ground), ``drive`` (sprocket profile / commanded speed), ``dynamics`` (EOM, RATTLE
step), ``system`` (state + kernels), ``vehicle`` (config -> model), ``simulator`` (settle, drive,
runs, snapshots), ``analysis`` (tensions, spans, engagement, link balance), ``errors``.
"""

from track_sim import _kernel_cache

_kernel_cache.guard()  # before any kernel module is imported: drop numba caches of edited kernels

from track_sim.errors import ConfigError, SimulationDiverged  # noqa: E402
from track_sim.simulator import Simulator, Snapshot  # noqa: E402
from track_sim.vehicle import Vehicle  # noqa: E402

__all__ = ["Vehicle", "Simulator", "Snapshot", "SimulationDiverged", "ConfigError"]
