"""track_fe: FE model of one track link, modal reduction, Duhamel filter, stresses. No rclpy.

Public API::

    from track_fe import LinkModel, StressEstimator, LOAD_GROUPS, ModalFilter, duhamel_simpson, solid_modes
    link = LinkModel.from_yaml("config/link_fe.yaml")
    est = StressEstimator(link, dt=1 / rate, gravity=9.81)   # every link of the default vehicle
    cols = est.update(bodies, contacts, joints, step)

Modules: mesh (geometry, hex mesh, element_at), blocks (2-D block meshing), solid (scikit-fem
assembly, modes, statics, stress recovery), loads (planar loads -> nodal forces), link
(LinkModel, cache), duhamel (ModalFilter, duhamel_simpson), stress (von Mises, principal),
estimator (StressEstimator), config (link_fe.yaml schema), tune (geometry matched to vehicle.yaml).
"""

from pathlib import Path

from track_sim._kernel_cache import guard

guard(Path(__file__).resolve().parent)
# ^ before any kernel module is imported: drop numba caches of edited kernels (they call each other)

from track_fe.duhamel import ModalFilter, duhamel_simpson  # noqa: E402
from track_fe.estimator import LOAD_GROUPS, STRESS_COMPONENTS, StressEstimator  # noqa: E402
from track_fe.link import LinkModel  # noqa: E402
from track_fe.solid import solid_modes  # noqa: E402

__all__ = ["LinkModel", "StressEstimator", "LOAD_GROUPS", "STRESS_COMPONENTS", "ModalFilter", "duhamel_simpson",
           "solid_modes"]
