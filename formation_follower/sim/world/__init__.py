"""The world: terrain, target paths, the target, the camera simulator.

Imports from ``core`` and ``sim``; never rclpy.
"""
