"""The control laws of the thesis (thrust, velocity, formation, shaping, yaw) and the
extensions (ring spacing, live size, feed-forward). Imports only from ``core``."""
