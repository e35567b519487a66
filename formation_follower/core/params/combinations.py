"""The checks of a parameter set as a whole (the resolved mapping of every key): the law
keys of Table 4, Sigma_m, the geofence, the avoided peers, the heights."""

from __future__ import annotations

from typing import Any

from ..laws.formation import peer_names
from .specs import LAW_KEYS, ParameterError


def resolve_law(out: dict[str, Any], where: str) -> None:
    """Make ``algorithm``, ``controlInput`` and ``controlOutput`` agree (Table 4), in place."""
    prefix = f"{where}: " if where else ""
    algo, cin, cout = out["algorithm"], out["controlInput"], out["controlOutput"]
    if algo:
        want_in, want_out = LAW_KEYS[algo]
        if (cin and cin != want_in) or (cout and cout != want_out):
            raise ParameterError(
                f"{prefix}algorithm = {algo!r}: contradicts controlInput = {cin!r} and "
                f"controlOutput = {cout!r} (Table 4: {algo} = {want_in} + {want_out})")
    else:
        cin = cin or "relativeDifference"
        cout = cout or "relativeMove"
        for name, keys in LAW_KEYS.items():
            if keys == (cin, cout):
                algo = name
        if not algo:
            raise ParameterError(
                f"{prefix}controlInput = {cin!r}, controlOutput = {cout!r}: not one of the "
                "three laws (original = cameraCoords + velocity, exact = relativeDifference "
                "+ velocity, mixing = relativeDifference + relativeMove)")
    out["algorithm"] = algo
    out["controlInput"], out["controlOutput"] = LAW_KEYS[algo]


def check_combinations(out: dict[str, Any], where: str) -> None:
    """Raise ``ParameterError`` for a Sigma_m, geofence, peer list or height that cannot work."""
    prefix = f"{where}: " if where else ""
    c11, c12, c21, c22 = out["c11"], out["c12"], out["c21"], out["c22"]
    if c12 != c21:
        raise ParameterError(f"{prefix}c12 = {c12}, c21 = {c21}: Sigma_m must be symmetric")
    if not (c11 > 0 and c11 * c22 - c12 * c21 > 0):
        raise ParameterError(
            f"{prefix}c11..c22 = {c11}, {c12}, {c21}, {c22}: Sigma_m must be positive definite")
    if not (out["geofenceMinX"] < out["geofenceMaxX"]
            and out["geofenceMinY"] < out["geofenceMaxY"]):
        raise ParameterError(
            f"{prefix}geofence x [{out['geofenceMinX']}, {out['geofenceMaxX']}], y "
            f"[{out['geofenceMinY']}, {out['geofenceMaxY']}]: each minimum must be below its "
            "maximum")
    try:
        peer_names(out["avoidancePeers"], 0, out["formationSize"])
    except ValueError as e:
        raise ParameterError(f"{prefix}{e}") from None
    if out["formationAltitude"] <= out["supposedInitialHeight"]:
        raise ParameterError(
            f"{prefix}formationAltitude = {out['formationAltitude']}: must be above "
            f"supposedInitialHeight = {out['supposedInitialHeight']} m")
