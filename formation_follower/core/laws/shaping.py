"""Output shaping: beta (27), filter (31), deadband (33), mixing (49)-(51); metres, world axes."""

from __future__ import annotations

import math

Vec2 = tuple[float, float]


def scale(x: Vec2, beta: float) -> Vec2:
    """(27) x'' = beta x^r."""
    return beta * x[0], beta * x[1]


def deadband(x: Vec2, m: float | None, m_max: float) -> Vec2:
    """(33): zero while the magnitude m is below noDoZone (no deadband when m is None)."""
    if m is not None and abs(m) < m_max:
        return 0.0, 0.0
    return x


class ExponentialFilter:
    """(31) y[k] = q x[k] + (1 - q) y[k-1] from zero; q = expFiltConst in (0, 1]."""

    def __init__(self, q: float) -> None:
        if not 0.0 < q <= 1.0:
            raise ValueError(f"expFiltConst = {q}: must be in (0, 1]")
        self.q = q
        self.y: Vec2 = (0.0, 0.0)

    def __call__(self, x: Vec2) -> Vec2:
        q = self.q
        # (31) x'''[k] = q x''[k] + (1 - q) x'''[k-1]
        self.y = (q * x[0] + (1.0 - q) * self.y[0], q * x[1] + (1.0 - q) * self.y[1])
        return self.y

    def reset(self) -> None:
        """Forget the filter state."""
        self.y = (0.0, 0.0)


def mix(x_t: Vec2 | None, p: Vec2 | None, w: float, beta: float) -> Vec2:
    """The mixing law (49) of x_t and p (m; None: missing), w in [-1, 1], fall-backs (51)."""
    if x_t is not None and p is not None:
        # (49) x_g = beta ((1 + w) x_t + (1 - w) p) / 2
        return (beta * 0.5 * ((1.0 + w) * x_t[0] + (1.0 - w) * p[0]),
                beta * 0.5 * ((1.0 + w) * x_t[1] + (1.0 - w) * p[1]))
    # (51) the remaining point, or zero
    if x_t is not None:
        return beta * x_t[0], beta * x_t[1]
    if p is not None:
        return beta * p[0], beta * p[1]
    return 0.0, 0.0


def clamp_length(x: Vec2, limit: float) -> Vec2:
    """Shorten ``x`` to at most ``limit`` metres, keeping its direction."""
    n = math.hypot(x[0], x[1])
    if n <= limit:
        return x
    k = limit / n
    return x[0] * k, x[1] * k
