"""The runners that fly a scenario: lockstep, rendered (vision in the loop), in-process
ROS nodes, one process per UAV.

Imports from every other package; only ``inprocess`` and the launcher's children use rclpy.
"""
