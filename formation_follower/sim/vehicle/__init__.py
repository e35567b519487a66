"""The vehicle: the point-mass UAV, the MPC stand-in and its QP, the tracker loop.

Imports from ``core`` and ``sim``; never rclpy.
"""
