"""The thesis' role rules: target, left and right neighbour among detections.

The level frame: x right, y down along gravity, z forward horizontal.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .detection import Detection

__all__ = ["RoleAreas", "assign_by_id", "assign_roles", "pixel_rays_level"]


@dataclass(frozen=True)
class RoleAreas:
    """The image areas of the thesis' role rules as angles from the horizon, radians.

    Below ``split_angle``: target; up to ``above_angle`` above: a neighbour; a neighbour
    within ``min_separation`` of the target is an error.
    """

    split_angle: float = 0.35
    above_angle: float = 0.35
    min_separation: float = 0.05


def pixel_rays_level(
    uv: np.ndarray, K: np.ndarray, D: np.ndarray | None, tilt: float, roll: float = 0.0,
    R_level_cv: np.ndarray | None = None,
) -> np.ndarray:
    """Unit rays (N, 3) of raw pixels (N, 2) in the camera's level frame.

    ``tilt``: optical axis below the horizontal, rad; ``roll``: about the optical axis, rad,
    right side down; ``R_level_cv`` replaces both (otherwise ``Rx(tilt) Rz(roll)``).
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 1, 2)
    D = np.zeros(5) if D is None else np.asarray(D, dtype=float)
    xy = cv2.undistortPoints(uv, np.asarray(K, float), D).reshape(-1, 2)
    ray = np.concatenate([xy, np.ones((xy.shape[0], 1))], axis=1)
    if R_level_cv is None:
        cr, sr = np.cos(roll), np.sin(roll)
        ct, st = np.cos(tilt), np.sin(tilt)
        Rz = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, ct, st], [0.0, -st, ct]])  # z_cv -> (0, s, c)
        R_level_cv = Rx @ Rz
    R_level_cv = np.asarray(R_level_cv, dtype=float)
    if R_level_cv.shape != (3, 3):
        raise ValueError(f"R_level_cv must be (3, 3), got {R_level_cv.shape}")
    ray = ray @ R_level_cv.T
    return ray / np.linalg.norm(ray, axis=1, keepdims=True)


def assign_roles(
    detections: list[Detection],
    K: np.ndarray,
    tilt: float,
    *,
    roll: float = 0.0,
    D: np.ndarray | None = None,
    areas: RoleAreas | None = None,
    R_level_cv: np.ndarray | None = None,
) -> tuple[Detection | None, Detection | None, Detection | None, list[str]]:
    """Target, left and right neighbour among non-ID patterns by the thesis' role rules.

    Rays are levelled as in ``pixel_rays_level``. A role with several candidates is left
    empty and reported, as are patterns above the neighbour areas and a neighbour too close
    to the target. Returns (target, left, right, one-line errors).
    """
    areas = areas if areas is not None else RoleAreas()
    errors: list[str] = []
    if not detections:
        return None, None, None, errors
    uv = np.array([[d.u, d.v] for d in detections])
    ray = pixel_rays_level(uv, K, D, tilt, roll, R_level_cv)
    depression = np.arctan2(ray[:, 1], np.hypot(ray[:, 0], ray[:, 2]))
    groups: dict[str, list[int]] = {"target": [], "left": [], "right": []}
    for i, dep in enumerate(depression):
        if dep > areas.split_angle:
            groups["target"].append(i)
        elif dep < -areas.above_angle:
            errors.append(f"pattern at ({uv[i, 0]:.0f}, {uv[i, 1]:.0f}) px is above the "
                          "neighbour areas")
        else:
            groups["left" if ray[i, 0] < 0.0 else "right"].append(i)
    chosen: dict[str, int | None] = {}
    for role, idx in groups.items():
        if len(idx) > 1:
            errors.append(f"{len(idx)} patterns in the {role} area")
        chosen[role] = idx[0] if len(idx) == 1 else None
    t = chosen["target"]
    if t is not None:
        for role in ("left", "right"):
            j = chosen[role]
            if j is not None and np.arccos(np.clip(ray[j] @ ray[t], -1, 1)) < areas.min_separation:
                errors.append(f"{role} neighbour too close to the target")
                chosen[role] = None

    def pick(i):
        return None if i is None else detections[i]

    return pick(t), pick(chosen["left"]), pick(chosen["right"]), errors


def assign_by_id(
    detections: list[Detection], target_id: int | None, left_id: int | None,
    right_id: int | None,
) -> tuple[Detection | None, Detection | None, Detection | None, list[str]]:
    """Target, left and right neighbour by decoded ID (None: role not looked for).

    Errors name IDs seen twice (role left empty), IDs of no role and unreadable IDs.
    """
    roles = {"target": target_id, "left": left_id, "right": right_id}
    wanted = {v for v in roles.values() if v is not None}
    if len(wanted) != sum(v is not None for v in roles.values()):
        raise ValueError(f"role ids {roles} must be distinct")
    errors: list[str] = []
    by_id: dict[int, list[Detection]] = {}
    for d in detections:
        if d.id is None:
            errors.append(f"pattern at ({d.u:.0f}, {d.v:.0f}) px has no readable id")
        elif d.id not in wanted:
            errors.append(f"pattern at ({d.u:.0f}, {d.v:.0f}) px has id {d.id} of no role")
        else:
            by_id.setdefault(d.id, []).append(d)
    out = []
    for role, ident in roles.items():
        found = by_id.get(ident, []) if ident is not None else []
        if len(found) > 1:
            errors.append(f"id {ident} ({role}) seen {len(found)} times")
        out.append(found[0] if len(found) == 1 else None)
    return out[0], out[1], out[2], errors
