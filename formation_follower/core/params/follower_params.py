"""The follower's parameters: one typed, validated object with the thesis's key names.

``FollowerParams`` has one attribute per row of the spec table (``param_specs``);
``make_params`` validates a mapping of thesis keys over the defaults, then the
combinations (Table 4's law keys, Sigma_m, the geofence, the avoided peers, the heights).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import make_dataclass
from typing import Any

from ..laws.formation import peer_names
from .specs import LAW_KEYS, PARAM_SPECS, SPEC_BY_NAME, ParameterError


class _ParamsMethods:
    """The derived quantities and helpers of ``FollowerParams`` (fields: the spec table)."""

    __slots__ = ()

    @property
    def law(self) -> str:
        """The control law: 'original', 'exact' or 'mixing'."""
        return self.algorithm

    @property
    def dt(self) -> float:
        """Delta_k, the control period, seconds (1 / rate)."""
        return 1.0 / self.rate

    @property
    def d_left(self) -> float:
        """d_L,init, metres."""
        return self.leftDistance or self.defaultDistance

    @property
    def d_right(self) -> float:
        """d_R,init, metres."""
        return self.rightDistance or self.defaultDistance

    @property
    def sigma_inv(self) -> tuple[float, float, float, float]:
        """Sigma_m^-1 of (1)/(46) as (i11, i12, i21, i22)."""
        c11, c12, c21, c22 = self.c11, self.c12, self.c21, self.c22
        det = c11 * c22 - c12 * c21
        return c22 / det, -c12 / det, -c21 / det, c11 / det

    @property
    def geofence_box(self) -> tuple[float, float, float, float]:
        """The geofence (x_min, x_max, y_min, y_max), world frame, metres."""
        return self.geofenceMinX, self.geofenceMaxX, self.geofenceMinY, self.geofenceMaxY

    @property
    def target_depth(self) -> float:
        """Height of the UAV above the target plane, metres (formation minus target height)."""
        return self.formationAltitude - self.supposedInitialHeight

    @property
    def values(self) -> dict[str, Any]:
        """Every key (thesis names) and its value, in the order of the spec table."""
        return {s.name: getattr(self, s.name) for s in PARAM_SPECS}

    def replace(self, where: str = "", **changes: Any) -> FollowerParams:
        """A new validated object with ``changes`` applied (thesis key names)."""
        return make_params({**self.values, **changes}, where=where)

    def as_dict(self) -> dict[str, Any]:
        """A plain dict of every key and its value."""
        return self.values


# One typed attribute per row of the spec table, named by its thesis key. Build it with
# make_params or load_params_file (params_file): the constructor alone does not validate.
FollowerParams = make_dataclass(
    "FollowerParams", [(s.name, s.type) for s in PARAM_SPECS], bases=(_ParamsMethods,),
    frozen=True, slots=True)
FollowerParams.__module__ = __name__
FollowerParams.__doc__ = """All follower parameters, validated: one attribute per thesis key.

Attributes are those of ``PARAM_SPECS`` (name, type, unit); see ``format_params``.
Build it with :func:`make_params` or ``params_file.load_params_file``.
"""


def make_params(values: Mapping[str, Any] | None = None, where: str = "",
                warnings: list[str] | None = None) -> FollowerParams:
    """Validate ``values`` (thesis key names) over the defaults.

    Parameters
    ----------
    values : mapping, optional
        Keys of Table 4 (and this project's additions); missing keys take defaults.
    where : str
        Names the source in error messages (a file path, "override", ...).
    warnings : list, optional
        Receives one line per unknown key (never used) and per key without effect.

    Raises
    ------
    ParameterError
        One line naming ``where``, the key, the value and the reason.
    """
    values = dict(values or {})
    out: dict[str, Any] = {}
    for key in values:
        if key not in SPEC_BY_NAME and warnings is not None:
            warnings.append(f"{where or 'parameters'}: unknown key {key!r} ignored")
    for spec in PARAM_SPECS:
        if spec.name in values:
            out[spec.name] = spec.check(values[spec.name], where)
            if not spec.effect and warnings is not None:
                warnings.append(f"{where or 'parameters'}: {spec.name} has no effect here "
                                f"({spec.description})")
        else:
            out[spec.name] = spec.default
    _resolve_law(out, where)
    _check_combinations(out, where)
    return FollowerParams(**out)


def _resolve_law(out: dict[str, Any], where: str) -> None:
    """Make ``algorithm``, ``controlInput`` and ``controlOutput`` agree (Table 4)."""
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


def _check_combinations(out: dict[str, Any], where: str) -> None:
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
    try:  # issue 16: the list of avoided UAVs must be readable
        peer_names(out["avoidancePeers"], 0, out["formationSize"])
    except ValueError as e:
        raise ParameterError(f"{prefix}{e}") from None
    if out["formationAltitude"] <= out["supposedInitialHeight"]:
        raise ParameterError(
            f"{prefix}formationAltitude = {out['formationAltitude']}: must be above "
            f"supposedInitialHeight = {out['supposedInitialHeight']} m")
