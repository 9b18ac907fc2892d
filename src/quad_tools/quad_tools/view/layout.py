"""The view's blueprint: the 3D scene beside the plots (the paper's Fig. 7 and 8), the camera below."""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from .scene import ATTITUDE, Paths


def _plots(paths: Paths) -> rrb.Vertical:
    views = [rrb.TimeSeriesView(origin=paths.plot("altitude"), name=f"{paths.name} altitude (m)")]
    views += [rrb.TimeSeriesView(origin=paths.plot(a), name=f"{paths.name} {a} (deg)") for a in ATTITUDE]
    views.append(rrb.TimeSeriesView(origin=paths.plot("motors"), name=f"{paths.name} rotor speeds (rad/s)"))
    return rrb.Vertical(*views)


def blueprint(vehicles: Sequence[Paths], cameras: Sequence[Paths] = ()) -> rrb.Blueprint:
    """The layout for these vehicles; ``cameras``: those whose frames have arrived."""
    scene: rrb.Container | rrb.View = rrb.Spatial3DView(origin="world", name="world")
    if cameras:
        frames = []
        for paths in cameras:
            frames += [
                rrb.Spatial2DView(origin=paths.image, name=f"{paths.name} camera"),
                rrb.Spatial2DView(origin=paths.depth, name=f"{paths.name} depth"),
            ]
        scene = rrb.Vertical(scene, rrb.Horizontal(*frames), row_shares=[3, 1])
    plots = _plots(vehicles[0]) if len(vehicles) == 1 else rrb.Tabs(*[_plots(p) for p in vehicles])
    return rrb.Blueprint(rrb.Horizontal(scene, plots, column_shares=[3, 2]), collapse_panels=True)
