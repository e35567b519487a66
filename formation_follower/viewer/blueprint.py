"""The viewer's layout: the 3-D scene, each UAV's camera, the time series and the
event log (a Rerun blueprint; the entity paths are those of ``rerun_scene``)."""

from __future__ import annotations

import numpy as np

from .scene_geometry import ring_radius
from .track import ViewSetup

#: Time-series views: entity folder under ``plots/`` -> title.
PLOTS = {"separation": "closest pair [m]", "gap": "largest bearing gap [deg]",
         "visibility": "cameras on the target", "speed": "speed [m/s]",
         "events": "events"}


def make_blueprint(setup: ViewSetup):
    """The blueprint for ``setup``'s UAVs; the 3-D view follows the target from behind
    and above the ring."""
    import rerun.blueprint as rrb

    start = setup.path[0] if len(setup.path) else np.zeros(3)
    back = 2.0 * ring_radius(setup) + 12.0
    eye = rrb.EyeControls3D(position=start + [-back, -back, 0.8 * back], look_target=start,
                            eye_up=[0.0, 0.0, 1.0], tracking_entity="world/target")
    cameras = [rrb.Spatial2DView(origin=f"cameras/{name}", name=f"{name} camera")
               for name in setup.names]
    plots = [rrb.TimeSeriesView(origin=f"plots/{key}", name=title)
             for key, title in PLOTS.items()]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Spatial3DView(origin="world", name="formation",
                                           eye_controls=eye),
                         rrb.Horizontal(*plots), row_shares=[3, 1]),
            rrb.Vertical(rrb.Grid(*cameras),
                         rrb.TextLogView(origin="events", name="events"), row_shares=[3, 1]),
            column_shares=[3, 2]),
        collapse_panels=True)
