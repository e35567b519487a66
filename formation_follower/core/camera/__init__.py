"""The camera: intrinsics, mount, projection and reprojection (35)-(45), distortion.
Imports only from ``core``."""
