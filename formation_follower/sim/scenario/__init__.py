"""The scenario file: sections, validation, faults, ``--set`` overrides, and what it builds.

Imports from ``core`` and ``sim``; never rclpy.
"""
