"""DDS set-up shared by every process of the suite (nodes, recorder, replay, launcher).

:func:`use_suite_profile` points Fast DDS at a default profile for every writer and reader the
process creates; call it before ``rclpy.init``:

* **a 20 ms writer heartbeat** (the default is 3 s): a reliable sample dropped by the shared-memory
  transport under a burst is resent within 20 ms instead of up to 3 s, which keeps 1 kHz streams
  lossless with the suite's history depths (see :mod:`track_twin.topics`) and bounds the latency
  tail;
* **history memory that is given back** (``DYNAMIC``, Fast DDS's ``DYNAMIC_RESERVE_MEMORY_MODE``,
  instead of rmw_fastrtps' ``PREALLOCATED_WITH_REALLOC``): a reader or writer history that fills
  while its peer lags (the recorder behind a loaded host holds up to its 1000-deep queues of
  ~50 kB instants) frees each sample's payload once it is taken or acknowledged. Under rmw's
  policy every payload ever allocated stays in the history's pool: a 2 s stall of the recorder
  kept +30 MB for the rest of its run, the growth a long soak saw. The freed heap goes back to
  the OS through :class:`track_twin.runtime.memory.HeapTrim`.

rmw_fastrtps applies its own memory policy, publication mode and data-sharing setting over the
XML's unless ``RMW_FASTRTPS_USE_QOS_FROM_XML=1``; this module sets it and writes rmw's other two
choices into the profile (synchronous publication, or ``RMW_FASTRTPS_PUBLICATION_MODE`` if the
user set it; data sharing off), so only the memory policy changes. The ROS QoS of each endpoint
(reliability, depth, durability) is still applied over the profile by rmw. No effect if the user
already set ``FASTRTPS_DEFAULT_PROFILES_FILE`` / ``FASTDDS_DEFAULT_PROFILES_FILE`` or
``RMW_FASTRTPS_USE_QOS_FROM_XML``, or uses another RMW.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

HEARTBEAT_NS = 20_000_000

_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="track_twin_writer" is_default_profile="true">
    <qos>
      <publishMode><kind>{mode}</kind></publishMode>
      <data_sharing><kind>OFF</kind></data_sharing>
    </qos>
    <times><heartbeatPeriod><sec>0</sec><nanosec>{heartbeat_ns}</nanosec></heartbeatPeriod></times>
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_writer>
  <data_reader profile_name="track_twin_reader" is_default_profile="true">
    <qos>
      <data_sharing><kind>OFF</kind></data_sharing>
    </qos>
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_reader>
</profiles>
"""

USER_SETTINGS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE", "RMW_FASTRTPS_USE_QOS_FROM_XML")


def profile_xml(publication_mode: str | None = None) -> str:
    """The suite's Fast DDS profile; ``publication_mode`` as rmw_fastrtps' environment variable
    ``RMW_FASTRTPS_PUBLICATION_MODE`` (``ASYNCHRONOUS``; anything else is rmw's default,
    synchronous)."""
    mode = "ASYNCHRONOUS" if (publication_mode or "").upper() == "ASYNCHRONOUS" else "SYNCHRONOUS"
    return _PROFILE.format(mode=mode, heartbeat_ns=HEARTBEAT_NS)


def uses_fastrtps() -> bool:
    """True if this process's RMW is rmw_fastrtps (the default RMW of Jazzy)."""
    return os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") in ("", "rmw_fastrtps_cpp",
                                                                         "rmw_fastrtps_dynamic_cpp")


def use_suite_profile() -> Path | None:
    """Point Fast DDS at the suite's profile (see the module) for the endpoints this process
    creates from now on; call before ``rclpy.init``. Returns the profile's path, or None if the
    user's own settings are kept (one of :data:`USER_SETTINGS` set, another RMW) or no temp
    directory is writable (Fast DDS's defaults are kept)."""
    if any(os.environ.get(k) for k in USER_SETTINGS) or not uses_fastrtps():
        return None
    text = profile_xml(os.environ.get("RMW_FASTRTPS_PUBLICATION_MODE"))
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = Path(tempfile.gettempdir()) / f"track_twin_fastdds_{os.getuid()}_{digest}.xml"
    try:
        if not path.is_file() or path.read_text() != text:
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(text)
            os.replace(tmp, path)
    except OSError:
        return None
    os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(path)
    os.environ["RMW_FASTRTPS_USE_QOS_FROM_XML"] = "1"
    return path
