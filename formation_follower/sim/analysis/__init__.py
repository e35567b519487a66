"""What a run leaves: the stream recorder, the run log, metrics, bearings and plots.

Imports from ``core`` and ``sim``; never rclpy.
"""
