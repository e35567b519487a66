"""Estimating the target: the Kalman filter, the jump gate, slope correction (52)-(56).

Imports only from ``core``.
"""
