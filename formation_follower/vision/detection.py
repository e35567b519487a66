"""The detector's result record: one detected WhyCon-style pattern."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Detection"]


@dataclass(frozen=True)
class Detection:
    """One detected pattern.

    Pixels of the raw (distorted) image: centre (``u``, ``v``), ``area_px`` (the ring and
    what it encloses), full moment-ellipse axes ``major_px`` / ``minor_px``, ``bbox``
    (x0, y0, x1, y1), end exclusive. ``position`` (3,) in the optical frame, m; ``normal``
    (3,) unit, towards the camera; ``id`` None when the pattern has none or it is unreadable.
    """

    u: float
    v: float
    position: np.ndarray
    normal: np.ndarray
    id: int | None
    area_px: int
    major_px: float
    minor_px: float
    roundness: float
    bbox: tuple[int, int, int, int]
