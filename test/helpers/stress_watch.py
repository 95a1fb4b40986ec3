"""Watch a running suite from inside one network namespace (the test process itself cannot join
it): subscribes to /track/link_stress and /diagnostics and exits 0 as soon as the simulation node
said it finished (its ``finished`` status with ``last_step``) and the LinkStress of that last step
arrived, i.e. the stress node answered every published instant. Prints one JSON line then.
Exit 1 after ``timeout`` seconds. usage: stress_watch.py [timeout]"""

import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import ExternalShutdownException

from track_twin.bag.cdr import header_step
from track_twin.topics import message_class, qos_profile


def main() -> int:
    timeout = float(sys.argv[1]) if len(sys.argv) > 1 else 120.0
    rclpy.init()
    node = rclpy.create_node("stress_watch")
    state = {"stress_steps": 0, "last_stress_step": -1, "sim_last_step": None, "published": None}

    def on_stress(raw: bytes) -> None:
        state["stress_steps"] += 1
        state["last_stress_step"] = max(state["last_stress_step"], header_step(raw))

    def on_diag(msg) -> None:
        for st in msg.status:
            if st.name == "track_sim_node: simulation" and st.message == "finished":
                v = {kv.key: kv.value for kv in st.values}
                state["sim_last_step"], state["published"] = int(v["last_step"]), int(v["published"])

    node.create_subscription(message_class("track_msgs/msg/LinkStress"), "/track/link_stress", on_stress,
                             qos_profile("/track/link_stress"), raw=True)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, qos_profile("/diagnostics"))
    print("ready", flush=True)
    deadline = time.monotonic() + timeout
    code = 1
    try:
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
            if state["sim_last_step"] is not None and state["last_stress_step"] >= state["sim_last_step"]:
                code = 0
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    print(json.dumps(state), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
