"""Echo node for the cross-process round-trip test: subscribes to IN and republishes every
message unchanged on OUT. usage: dds_echo.py <pkg/msg/Type> <in_topic> <out_topic>"""

import importlib
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy


def main() -> None:
    type_name, in_topic, out_topic = sys.argv[1:4]
    pkg, _, cls = type_name.split("/")
    msg_type = getattr(importlib.import_module(f"{pkg}.msg"), cls)
    rclpy.init()
    node = rclpy.create_node("dds_echo")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(msg_type, out_topic, qos)
    node.create_subscription(msg_type, in_topic, pub.publish, qos)
    print("ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
