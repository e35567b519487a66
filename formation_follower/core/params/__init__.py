"""The follower's parameters: the spec table of every key, the typed object, the files.
Imports only from ``core`` (no rclpy, no sim)."""
