"""track_sim: planar multibody dynamics of the tracked vehicle (the paper, sections 2-5). No rclpy."""
