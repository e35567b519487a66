"""formation_follower: a formation of camera UAVs following a moving ground target."""

__version__ = "0.1.0"
