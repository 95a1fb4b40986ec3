"""track_fe: FE model of one track link, modal reduction, Duhamel filter, stresses. No rclpy."""
