"""WhyCon-style circular patterns: geometry, the ID necklace and a placed marker.

A black ring around a white disc on a white sheet (thesis figure 16); the optional
ID necklace of figure 18 sits inside the ring (docs/vision.md, The pattern).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

#: WhyCon's default proportion: a 50 mm white disc in a 122 mm black ring.
WHYCON_INNER_RATIO = 50.0 / 122.0
MIN_ID_BITS = 3
MAX_ID_BITS = 16


def _rotations(codes: np.ndarray, bits: int) -> np.ndarray:
    """All cyclic rotations (M, n) of n-bit codes (M,); column j: rotated by j sectors."""
    mask = (1 << bits) - 1
    j = np.arange(bits, dtype=np.int64)[None, :]
    c = codes.astype(np.int64)[:, None]
    return ((c >> j) | (c << (bits - j))) & mask


def canonical_rotation(code: int, bits: int) -> int:
    """The smallest of the ``bits`` cyclic rotations of ``code`` (rotation-invariant ID)."""
    _check_bits(bits)
    if not 0 <= int(code) < (1 << bits):
        raise ValueError(f"code {code} does not fit in {bits} bits")
    return int(_rotations(np.array([int(code)]), bits).min())


def _check_bits(bits: int) -> None:
    if not MIN_ID_BITS <= int(bits) <= MAX_ID_BITS:
        raise ValueError(f"id_bits {bits} out of range [{MIN_ID_BITS}, {MAX_ID_BITS}]")


@lru_cache(maxsize=16)
def _valid_ids_cached(bits: int) -> tuple[int, ...]:
    codes = np.arange(1 << bits, dtype=np.int64)
    rot = _rotations(codes, bits)
    canonical = rot.min(axis=1) == codes
    aperiodic = ~np.any(rot[:, 1:] == codes[:, None], axis=1)
    return tuple(int(c) for c in codes[canonical & aperiodic])


def valid_ids(bits: int) -> list[int]:
    """Sorted canonical codes of the aperiodic ``bits``-sector necklaces (Lyndon words)."""
    _check_bits(bits)
    return list(_valid_ids_cached(int(bits)))


def id_sectors(id_: int, bits: int) -> np.ndarray:
    """Sector colours (n,) of an ID: True where sector k is black."""
    return ((int(id_) >> np.arange(bits)) & 1).astype(bool)


@dataclass(frozen=True)
class WhyconPattern:
    """A WhyCon-style pattern; diameters in metres.

    ``inner_diameter`` None: WhyCon's 50/122 of the outer one; ``id_bits`` 0: no ID;
    ``id_band``: the sector annulus in outer radii; ``paper``: side of the white sheet in
    outer diameters (0: none).
    """

    outer_diameter: float = 0.4
    inner_diameter: float | None = None
    id_bits: int = 0
    id: int | None = None
    id_band: tuple[float, float] = (0.6, 0.8)
    paper: float = 1.5
    _sectors: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not np.isfinite(self.outer_diameter) or self.outer_diameter <= 0.0:
            raise ValueError(f"outer_diameter {self.outer_diameter} must be > 0 m")
        inner = (
            WHYCON_INNER_RATIO * self.outer_diameter
            if self.inner_diameter is None
            else float(self.inner_diameter)
        )
        if not 0.0 < inner < self.outer_diameter:
            raise ValueError(f"inner_diameter {inner} must be in (0, outer_diameter)")
        object.__setattr__(self, "inner_diameter", inner)
        lo, hi = (float(x) for x in self.id_band)
        if self.id_bits:
            _check_bits(self.id_bits)
            if not inner / self.outer_diameter < lo < hi < 1.0:
                raise ValueError(
                    f"id_band {self.id_band} must lie inside the black ring "
                    f"({inner / self.outer_diameter:.3f}, 1)"
                )
            if self.id not in _valid_ids_cached(int(self.id_bits)):
                raise ValueError(
                    f"id {self.id} is not a valid {self.id_bits}-bit necklace (see valid_ids)"
                )
            sectors = id_sectors(self.id, self.id_bits)
        else:
            if self.id is not None:
                raise ValueError(f"id {self.id} given for a pattern with id_bits 0")
            sectors = np.zeros(0, dtype=bool)
        if self.paper != 0.0 and self.paper < 1.0:
            raise ValueError(f"paper {self.paper} must be 0 (none) or >= 1 outer diameter")
        object.__setattr__(self, "id_band", (lo, hi))
        object.__setattr__(self, "_sectors", sectors)

    @property
    def outer_radius(self) -> float:
        """Outer radius of the black ring, metres."""
        return 0.5 * self.outer_diameter

    @property
    def inner_radius(self) -> float:
        """Radius of the white centre disc, metres."""
        return 0.5 * float(self.inner_diameter)

    @property
    def area_ratio(self) -> float:
        """Area of the white disc over the whole pattern's, (D_i / D_o)**2."""
        return (float(self.inner_diameter) / self.outer_diameter) ** 2

    @property
    def half_extent(self) -> float:
        """Half side of the square holding the pattern and its sheet, metres."""
        return 0.5 * self.outer_diameter * max(self.paper, 1.0)

    def reflectance(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(white, inside) masks at in-plane points ``a``, ``b`` (m, along the marker's axes)."""
        r2 = a * a + b * b
        ro, ri = self.outer_radius, self.inner_radius
        black = (r2 >= ri * ri) & (r2 < ro * ro)
        if self.id_bits:
            lo, hi = self.id_band[0] * ro, self.id_band[1] * ro
            band = (r2 >= lo * lo) & (r2 < hi * hi)
            phi = np.mod(np.arctan2(b, a), 2.0 * np.pi)
            k = np.minimum((phi * (self.id_bits / (2.0 * np.pi))).astype(np.int64),
                           self.id_bits - 1)
            black &= ~band | self._sectors[k]
        if self.paper:
            h = self.half_extent
            inside = (np.abs(a) <= h) & (np.abs(b) <= h)
        else:
            inside = r2 < ro * ro
        return ~black, inside


@dataclass
class Marker:
    """A pattern placed in the world (ENU, metres).

    Only the front face (``normal``) is visible; ``angle``: in-plane rotation about the
    normal, rad, counter-clockwise from the front; ``black``, ``white``: grey levels.
    """

    pattern: WhyconPattern
    centre: np.ndarray
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    angle: float = 0.0
    black: float = 20.0
    white: float = 230.0

    def __post_init__(self) -> None:
        self.centre = np.asarray(self.centre, dtype=float).reshape(3)
        n = np.asarray(self.normal, dtype=float).reshape(3)
        norm = float(np.linalg.norm(n))
        if not np.all(np.isfinite(self.centre)) or not np.isfinite(norm) or norm < 1e-9:
            raise ValueError(f"marker centre {self.centre} / normal {n} must be finite, n != 0")
        self.normal = n / norm

    def axes(self) -> np.ndarray:
        """Rows e1, e2, n (3, 3) of the marker's frame in the world (e1 x e2 = n)."""
        n = self.normal
        ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        e1 = ref - n * float(n @ ref)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        c, s = np.cos(self.angle), np.sin(self.angle)
        return np.stack([c * e1 + s * e2, -s * e1 + c * e2, n])
