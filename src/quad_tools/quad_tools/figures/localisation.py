"""``quadsim eval``'s figure: an estimate against the ground truth, and its absolute error over time.

Top left the path from above (x, y), top right the height; below, each position axis against
time and the APE's translation and rotation parts. The estimate is drawn aligned, as scored.
"""

from __future__ import annotations

from pathlib import Path

from quad_tools.trajectory.evaluate import Evaluation

from .paper import ESTIMATE, MEASURED, new_figure, paper_style, save


def write_estimate_figure(evaluation: Evaluation, topic: str, path: Path) -> Path:
    """Draw ``evaluation`` into ``path`` (PNG)."""
    ref, est = evaluation.reference, evaluation.estimate
    t0 = ref.stamps_ns[0]
    t_ref, t_est = (ref.stamps_ns - t0) * 1e-9, (est.stamps_ns - t0) * 1e-9
    with paper_style():
        fig = new_figure(10.0, 8.0)
        grid = fig.add_gridspec(3, 2)
        top = fig.add_subplot(grid[0, 0])
        top.plot(ref.positions[:, 0], ref.positions[:, 1], color=MEASURED, label="ground truth")
        top.plot(est.positions[:, 0], est.positions[:, 1], ".", color=ESTIMATE, markersize=3, label=topic)
        top.set_aspect("equal", adjustable="datalim")
        top.set_xlabel("x [m]")
        top.set_ylabel("y [m]")
        top.set_title(f"path from above ({evaluation.alignment.value} alignment)")
        top.legend(loc="best")
        for k, (axis, name) in enumerate(((grid[0, 1], "z"), (grid[1, 0], "x"), (grid[1, 1], "y"))):
            ax = fig.add_subplot(axis)
            index = {"x": 0, "y": 1, "z": 2}[name]
            ax.plot(t_ref, ref.positions[:, index], color=MEASURED, label="ground truth")
            ax.plot(t_est, est.positions[:, index], ".", color=ESTIMATE, markersize=3, label=topic)
            ax.set_ylabel(f"{name} [m]")
            ax.set_xlabel("t [s] (first associated pose = 0)")
            if k == 0:
                ax.legend(loc="best")
        trans = fig.add_subplot(grid[2, 0])
        trans.plot(t_est, evaluation.ape.translation_m * 100.0, color=ESTIMATE)
        trans.set_ylabel("APE translation [cm]")
        trans.set_xlabel("t [s]")
        trans.set_title(f"rmse {evaluation.ape.translation.rmse * 100:.2f} cm")
        rot = fig.add_subplot(grid[2, 1])
        rot.plot(t_est, evaluation.ape.rotation_deg, color=ESTIMATE)
        rot.set_ylabel("APE rotation [deg]")
        rot.set_xlabel("t [s]")
        rot.set_title(f"rmse {evaluation.ape.rotation.rmse:.3f} deg")
        return save(fig, path)
