"""formation-track: convert a GPX track into the CSV of ``target.path: {type: file}``.

``formation-track track.gpx > track.csv`` writes ``t,x,y`` (``t,x,y,z`` with
``--elevation``): seconds since the first track point, and metres east, north (and up)
of the first point in its local ENU frame (WGS 84: geodetic -> ECEF -> ENU). Every
``trkpt`` of every track and segment, in file order, needs ``lat``, ``lon`` and a
``time``; a bad file is refused with one line naming it, the line and the reason.
The GPX is read with the standard library's expat parser (no DTDs or entities fetched).
"""

from __future__ import annotations

import argparse
import math
import sys
from datetime import datetime
from pathlib import Path
from xml.parsers import expat

__all__ = ["GpxError", "enu", "main", "read_gpx", "to_csv"]

#: WGS 84: semi-major axis (m) and first eccentricity squared.
WGS84_A = 6378137.0
WGS84_E2 = 6.69437999014e-3


class GpxError(ValueError):
    """A GPX file that cannot be converted: ``"<path> line <n>: <reason>"``."""


def _ecef(lat: float, lon: float, h: float) -> tuple[float, float, float]:
    """Earth-centred, earth-fixed coordinates (m) of a WGS 84 point (degrees, m)."""
    p, q = math.radians(lat), math.radians(lon)
    n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * math.sin(p) ** 2)
    return ((n + h) * math.cos(p) * math.cos(q), (n + h) * math.cos(p) * math.sin(q),
            (n * (1.0 - WGS84_E2) + h) * math.sin(p))


def enu(origin: tuple[float, float, float],
        point: tuple[float, float, float]) -> tuple[float, float, float]:
    """East, north, up (m) of ``point`` from ``origin``, both (lat deg, lon deg, height m)."""
    x0, y0, z0 = _ecef(*origin)
    x, y, z = _ecef(*point)
    dx, dy, dz = x - x0, y - y0, z - z0
    p, q = math.radians(origin[0]), math.radians(origin[1])
    east = -math.sin(q) * dx + math.cos(q) * dy
    north = (-math.sin(p) * math.cos(q) * dx - math.sin(p) * math.sin(q) * dy
             + math.cos(p) * dz)
    up = math.cos(p) * math.cos(q) * dx + math.cos(p) * math.sin(q) * dy + math.sin(p) * dz
    return (east, north, up)


class _Reader:
    """Collects the track points of a GPX file: (line, lat, lon, ele or None, time)."""

    def __init__(self, name: str) -> None:
        self.name, self.points, self.text = name, [], None
        self.point: dict | None = None
        self.parser = expat.ParserCreate()
        self.parser.StartElementHandler = self.start
        self.parser.EndElementHandler = self.end
        self.parser.CharacterDataHandler = self.data

    def fail(self, reason: str) -> GpxError:
        return GpxError(f"{self.name} line {self.parser.CurrentLineNumber}: {reason}")

    def start(self, tag: str, attrs: dict) -> None:
        tag = tag.rpartition(":")[2]
        if tag == "trkpt":
            self.point = {"line": self.parser.CurrentLineNumber, "ele": None, "time": None}
            for key, low, high in (("lat", -90.0, 90.0), ("lon", -180.0, 180.0)):
                text = attrs.get(key)
                try:
                    value = float(text)
                except (TypeError, ValueError):
                    raise self.fail(f"trkpt {key} {text!r} is not a number") from None
                if not low <= value <= high:
                    raise self.fail(f"trkpt {key} {value:g} is outside [{low:g}, {high:g}]")
                self.point[key] = value
        elif self.point is not None and tag in ("ele", "time"):
            self.text = []

    def data(self, text: str) -> None:
        if self.text is not None:
            self.text.append(text)

    def end(self, tag: str) -> None:
        tag = tag.rpartition(":")[2]
        if self.point is None:
            return
        if tag in ("ele", "time") and self.text is not None:
            self.point[tag] = self.value(tag, "".join(self.text).strip())
            self.text = None
        elif tag == "trkpt":
            if self.point["time"] is None:
                raise self.fail("trkpt without a time")
            self.points.append(self.point)
            self.point = None

    def value(self, tag: str, text: str) -> float:
        try:
            if tag == "ele":
                v = float(text)
            else:
                v = datetime.fromisoformat(text.replace("Z", "+00:00")).timestamp()
        except ValueError:
            raise self.fail(f"{tag} {text!r} is not {'a number' if tag == 'ele' else 'a time'}"
                            ) from None
        if not math.isfinite(v):
            raise self.fail(f"{tag} {text!r} is not finite")
        return v


def read_gpx(path: str) -> list[dict]:
    """The track points of a GPX file: dicts of ``line``, ``lat``, ``lon`` (degrees),
    ``ele`` (m or None) and ``time`` (POSIX seconds); GpxError on a bad file."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise GpxError(f"{path}: file not found") from None
    except OSError as err:
        raise GpxError(f"{path}: cannot read ({err.strerror})") from None
    reader = _Reader(path)
    try:
        reader.parser.Parse(data, True)
    except expat.ExpatError as err:
        raise GpxError(f"{path} line {err.lineno}: not well-formed XML "
                       f"({expat.ErrorString(err.code)})") from None
    if not reader.points:
        raise GpxError(f"{path}: no track points (trkpt)")
    for a, b in zip(reader.points[:-1], reader.points[1:], strict=True):
        if b["time"] < a["time"]:
            raise GpxError(f"{path} line {b['line']}: time goes backwards")
    return reader.points


def to_csv(points: list[dict], elevation: bool, name: str = "GPX") -> str:
    """The CSV text (header ``t,x,y`` or ``t,x,y,z``) of the track points, ENU about the
    first one."""
    if elevation and any(p["ele"] is None for p in points):
        line = next(p["line"] for p in points if p["ele"] is None)
        raise GpxError(f"{name} line {line}: trkpt without an ele (needed by --elevation)")
    first = points[0]
    origin = (first["lat"], first["lon"], first["ele"] or 0.0)
    lines = ["t,x,y,z" if elevation else "t,x,y"]
    for p in points:
        e, n, u = enu(origin, (p["lat"], p["lon"], p["ele"] if elevation else origin[2]))
        row = [p["time"] - first["time"], e, n] + ([u] if elevation else [])
        lines.append(",".join(f"{v:.3f}" for v in row))
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``formation-track``."""
    ap = argparse.ArgumentParser(prog="formation-track", description=__doc__.splitlines()[0])
    ap.add_argument("gpx", help="GPX file with one or more tracks (trk/trkseg/trkpt)")
    ap.add_argument("--elevation", action="store_true",
                    help="write z (metres up from the first point) from each point's ele")
    args = ap.parse_args(argv)
    try:
        sys.stdout.write(to_csv(read_gpx(args.gpx), args.elevation, args.gpx))
    except GpxError as err:
        print(f"formation-track: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
