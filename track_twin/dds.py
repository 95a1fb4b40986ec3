"""DDS set-up shared by every process of the suite (nodes, recorder, replay, launcher).

:func:`use_short_heartbeat` points Fast DDS at a default writer profile with a 20 ms heartbeat
(the default is 3 s): a reliable sample dropped by the shared-memory transport under a burst is
resent within 20 ms instead of up to 3 s, which keeps 1 kHz streams lossless with the suite's
history depths (see :mod:`track_twin.topics`) and bounds the latency tail. Call it before
``rclpy.init``.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

_FASTDDS_XML = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <publisher profile_name="track_twin_writer" is_default_profile="true">
    <times><heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod></times>
  </publisher>
</profiles>
"""


def use_short_heartbeat() -> None:
    """Point Fast DDS at a default writer profile with a 20 ms heartbeat; call before rclpy.init.

    Any publishing process of the suite benefits (a reliable sample dropped by the shared-memory
    transport is resent within 20 ms instead of up to 3 s). No effect if the user already set
    ``FASTRTPS_DEFAULT_PROFILES_FILE`` / ``FASTDDS_DEFAULT_PROFILES_FILE`` or uses another RMW.
    """
    if os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") or os.environ.get("FASTDDS_DEFAULT_PROFILES_FILE"):
        return
    path = Path(tempfile.gettempdir()) / f"track_twin_fastdds_heartbeat_{os.getuid()}.xml"
    try:
        if not path.is_file() or path.read_text() != _FASTDDS_XML:
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(_FASTDDS_XML)
            os.replace(tmp, path)
    except OSError:  # no writable temp dir: keep the Fast DDS defaults
        return
    os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(path)
