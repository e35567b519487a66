"""The control laws of the thesis (thrust, velocity, formation, shaping, yaw) and the ring
extensions. Imports only from ``core``."""
