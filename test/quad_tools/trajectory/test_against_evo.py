"""quadsim eval's APE and RPE equal evo's to 1e-6, evo run on the TUM files quadsim export writes, for each alignment.

evo (GPL-3) is only ever imported here, as the independent check (docs/localisation.md).
evo has no position-and-yaw alignment, so for ``posyaw`` evo scores the aligned estimate
quadsim eval writes, without aligning it again; test_align.py checks the alignment itself.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from evo.core import metrics, sync
from evo.tools import file_interface
from synthetic_pose_bag import PoseBagSpec, write_pose_bag

from quad_tools.cli.main import main

SPEC = PoseBagSpec(duration=6.0, scale=1.15, yaw=0.4, offset=(0.5, -1.0, 0.2), noise=0.02)
DELTA = 1.0
TOL = 1e-6


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run = tmp_path_factory.mktemp("evo") / "run"
    write_pose_bag(run / "bag", SPEC)
    (run / "summary.json").write_text("{}\n")
    assert main(["export", str(run), "--format", "tum", "--estimate", "/est"]) == 0
    return run


def _evo(ref_file: Path, est_file: Path, alignment: str) -> dict[str, dict[str, float]]:
    ref = file_interface.read_tum_trajectory_file(str(ref_file))
    est = file_interface.read_tum_trajectory_file(str(est_file))
    ref, est = sync.associate_trajectories(ref, est, max_diff=0.01)
    if alignment in ("se3", "sim3"):
        est.align(ref, correct_scale=alignment == "sim3")
    out: dict[str, dict[str, float]] = {}
    for name, relation in (
        ("translation", metrics.PoseRelation.translation_part),
        ("rotation", metrics.PoseRelation.rotation_angle_deg),
    ):
        ape = metrics.APE(relation)
        ape.process_data((ref, est))
        out[f"ape_{name}"] = ape.get_all_statistics()
        rpe = metrics.RPE(relation, delta=DELTA, delta_unit=metrics.Unit.meters, all_pairs=False)
        rpe.process_data((ref, est))
        out[f"rpe_{name}"] = rpe.get_all_statistics()
    return out


def _ours(run: Path, alignment: str) -> dict[str, Any]:
    assert main(["eval", str(run), "--estimate", "/est", "--align", alignment, "--rpe-delta", str(DELTA)]) == 0
    return json.loads((run / "summary.json").read_text())["localisation"]["/est"]


@pytest.mark.parametrize("alignment", ["none", "se3", "sim3", "posyaw"])
def test_ape_and_rpe_equal_evo(run: Path, alignment: str) -> None:
    ours = _ours(run, alignment)
    export = run / "export" / "tum"
    if alignment == "posyaw":
        theirs = _evo(run / "eval" / "est_groundtruth.tum", run / "eval" / "est_aligned.tum", "none")
    else:
        theirs = _evo(export / "groundtruth.tum", export / "est.tum", alignment)
    unit = {"translation": "m", "rotation": "deg"}
    compared = 0
    for key, stats in theirs.items():
        part = key.split("_")[1]
        for stat in ("rmse", "mean", "median", "std", "min", "max", "sse"):
            mine = ours[f"{key}_{stat}_{unit[part]}"]
            assert mine == pytest.approx(stats[stat], abs=TOL, rel=TOL), f"{alignment} {key} {stat}"
            compared += 1
    assert compared == 28
    # The numbers are not trivially equal: the alignments do differ, and none of them is exact.
    assert ours["ape_translation_rmse_m"] > 1e-3


def test_the_alignments_give_different_figures(run: Path) -> None:
    rmse = {a: _ours(run, a)["ape_translation_rmse_m"] for a in ("none", "se3", "sim3", "posyaw")}
    assert rmse["sim3"] < rmse["se3"] < rmse["none"]
    assert rmse["posyaw"] >= rmse["se3"] - 1e-9  # four degrees of freedom fit no better than six
    assert np.isclose(_ours(run, "sim3")["alignment_scale"], 1 / SPEC.scale, rtol=0.02)
