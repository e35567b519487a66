"""The ROS-free control core (no rclpy, no cv2 at import); it re-exports nothing."""
