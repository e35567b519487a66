"""The runners that fly a scenario: lockstep, rendered, in-process ROS nodes, one process
per UAV. Only ``inprocess`` and the launcher's children use rclpy."""
