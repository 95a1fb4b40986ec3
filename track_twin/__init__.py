"""track_twin: the ROS 2 suite that joins track_sim and track_fe (nodes, launcher, bags, report,
dashboard). Importing this package imports nothing heavy: rclpy is imported only by node modules."""

__version__ = "0.1.0"
