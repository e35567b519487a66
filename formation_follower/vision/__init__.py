"""WhyCon-style patterns: a renderer with ground truth and a detector (thesis figures 16, 18).

No rclpy here; the ``detector`` node wraps ``WhyconDetector``. See docs/vision.md.
"""

from .pattern import Marker, WhyconPattern, canonical_rotation, id_sectors, valid_ids
from .render import (
    Scene,
    SceneSpec,
    random_scene,
    render_frame,
    render_scene,
    true_pixel,
    undistortion_grid,
    world_to_optical,
)
from .whycon import (
    Detection,
    RoleAreas,
    WhyconConfig,
    WhyconDetector,
    assign_by_id,
    assign_roles,
    circle_poses,
)

__all__ = [
    "Detection",
    "Marker",
    "RoleAreas",
    "Scene",
    "SceneSpec",
    "WhyconConfig",
    "WhyconDetector",
    "WhyconPattern",
    "assign_by_id",
    "assign_roles",
    "canonical_rotation",
    "circle_poses",
    "id_sectors",
    "random_scene",
    "render_frame",
    "render_scene",
    "true_pixel",
    "undistortion_grid",
    "valid_ids",
    "world_to_optical",
]
