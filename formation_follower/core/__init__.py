"""The ROS-free control core: everything the thesis computes, no rclpy (and no cv2 at import).
Import each name from the module that defines it (``formation_follower.core.follower``,
``formation_follower.core.params.follower_params`` ...): this package re-exports nothing."""
