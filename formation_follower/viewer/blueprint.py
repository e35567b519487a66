"""The viewer's layout: the 3-D scene, each UAV's camera, the time series and the
event log (a Rerun blueprint; the entity paths are those of ``rerun_scene``)."""

from __future__ import annotations

from .track import ViewSetup

#: Time-series views: entity folder under ``plots/`` -> title.
PLOTS = {"separation": "closest pair [m]", "gap": "largest bearing gap [deg]",
         "visibility": "cameras on the target", "speed": "speed [m/s]",
         "events": "events"}


def make_blueprint(setup: ViewSetup):
    """The blueprint for ``setup``'s UAVs."""
    import rerun.blueprint as rrb

    cameras = [rrb.Spatial2DView(origin=f"cameras/{name}", name=f"{name} camera")
               for name in setup.names]
    plots = [rrb.TimeSeriesView(origin=f"plots/{key}", name=title)
             for key, title in PLOTS.items()]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Spatial3DView(origin="world", name="formation"),
                         rrb.Horizontal(*plots), row_shares=[3, 1]),
            rrb.Vertical(rrb.Grid(*cameras),
                         rrb.TextLogView(origin="events", name="events"), row_shares=[3, 1]),
            column_shares=[3, 2]),
        collapse_panels=True)
