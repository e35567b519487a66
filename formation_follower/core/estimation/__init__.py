"""Estimating the target: the Kalman filters, the jump gate, slope correction, the shared
estimate."""
