"""quadsim plot on a sweep or tune directory: the numbers drawn are the medians, spreads and best-so-far."""

from __future__ import annotations

import argparse
import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from PIL import Image

from quad_tools.cli import plot as plot_cli
from quad_tools.cli.main import main
from quad_tools.errors import CliError
from quad_tools.figures import campaign

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
KP, KD, SEEDS = (20.0, 25.0, 30.0), (4.0, 6.0), (0, 1)
# (kp, kd, seed) -> status of the flights that are not ok: both seeds of (30, 6), one of (20, 4).
FAILED = {(30.0, 6.0, 0): "crashed", (30.0, 6.0, 1): "timeout", (20.0, 4.0, 1): "crashed"}
RESULT_HEAD = ["flight", "index", "roll.kp", "roll.kd", "altitude.kp", "seed", "status", "exit_code", "attempts"]
RESULT_FIGURES = ["altitude_rise_time", "altitude_overshoot_percent", "roll_rms_error_deg", "real_time_factor"]


def rms(kp: float, kd: float, seed: int) -> float:
    return kp / 10 + kd + 0.5 * seed


def write_csv(path: Path, header: Sequence[str], rows: Sequence[dict[str, Any]]) -> Path:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(header), restval="")
        writer.writeheader()
        writer.writerows(rows)
    return path


def sweep_rows(failed: dict[tuple[float, float, int], str] = FAILED) -> list[dict[str, Any]]:
    rows = []
    for kp in KP:
        for kd in KD:
            for seed in SEEDS:
                status = failed.get((kp, kd, seed), "ok")
                row: dict[str, Any] = {"flight": f"{len(rows):04d}", "index": len(rows), "roll.kp": kp}
                row |= {"roll.kd": kd, "altitude.kp": 5.0, "seed": seed, "status": status, "exit_code": 0}
                if status == "ok":  # a failed flight has no figures
                    row |= {"roll_rms_error_deg": rms(kp, kd, seed), "altitude_overshoot_percent": kp * 0.1}
                    row |= {"altitude_rise_time": "" if (kp, kd, seed) == (25.0, 4.0, 0) else 1.0, "attempts": 1}
                rows.append(row)
    return rows


@pytest.fixture
def sweep_dir(tmp_path: Path) -> Path:
    directory = tmp_path / "sweep"
    directory.mkdir()
    write_csv(directory / "results.csv", RESULT_HEAD + RESULT_FIGURES, sweep_rows())
    return directory


TRIAL_HEAD = ["index", "trial", "roll.kp", "roll.kd", "objective", "feasible", "baseline", "statuses"]
# trial, objective, feasible: Table II first; an infeasible better one; one without an objective.
TRIALS = [(0, 5.0, True), (1, 4.0, False), (2, math.inf, False), (3, 4.5, True), (4, 6.0, True), (5, 3.0, True)]


def trial_rows(trials: Sequence[tuple[int, float, bool]] = TRIALS) -> list[dict[str, Any]]:
    return [
        {
            "index": t,
            "trial": t,
            "roll.kp": 25.0 + 5 * t,
            "roll.kd": 6.0 - 0.5 * t,
            "objective": "inf" if math.isinf(obj) else obj,
            "feasible": feasible,
            "baseline": t == 0,
            "statuses": "ok" if math.isfinite(obj) else "crashed",
        }
        for t, obj, feasible in trials
    ]


@pytest.fixture
def tune_dir(sweep_dir: Path) -> Path:
    # A tune directory holds a results.csv of its flights too: trials.csv decides.
    write_csv(sweep_dir / "trials.csv", TRIAL_HEAD, list(reversed(trial_rows())))  # any order in the file
    return sweep_dir


def check_png(path: Path) -> None:
    assert path.is_file() and path.read_bytes()[:8] == PNG_MAGIC
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.width >= 700 and im.height >= 450


def find(ax: Axes, prefix: str) -> Line2D:
    (found,) = [x for x in ax.get_lines() if str(x.get_label()).startswith(prefix)]
    return found


def line(ax: Axes, prefix: str) -> tuple[np.ndarray, np.ndarray]:
    found = find(ax, prefix)
    return np.asarray(found.get_xdata(), float), np.asarray(found.get_ydata(), float)


def panels(fig: Figure) -> list[Axes]:
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]


# --- reading ----------------------------------------------------------------------------------


def test_read_sweep_finds_the_swept_gains_and_blanks_failed_flights(sweep_dir: Path) -> None:
    results = campaign.read_sweep(sweep_dir)
    assert results.swept == ("roll.kp", "roll.kd")  # altitude.kp takes one value: not swept
    assert int(results.ok.sum()) == 12 - len(FAILED)
    # The designer figures present, in the house order; real_time_factor is not one of them.
    assert list(results.figures) == ["roll_rms_error_deg", "altitude_overshoot_percent", "altitude_rise_time"]
    assert np.isnan(results.figures["roll_rms_error_deg"][~results.ok]).all()
    assert int(np.isnan(results.figures["altitude_rise_time"][results.ok]).sum()) == 1  # an empty cell


# --- sweep: one figure against one gain -------------------------------------------------------


def test_line_figure_plots_the_median_and_the_min_max_band(sweep_dir: Path) -> None:
    results = campaign.read_sweep(sweep_dir)
    fig = campaign.figure_sweep_line(results, "roll.kp")
    axes = panels(fig)
    assert [ax.get_title() for ax in axes] == [
        "roll rms error (deg)",
        "altitude overshoot (%)",
        "altitude rise time (s)",
    ]
    ax = axes[0]
    # Per kp, over the ok flights of both kd and both seeds.
    expect = {
        kp: [rms(kp, kd, s) for kd in KD for s in SEEDS if (kp, kd, s) not in FAILED] for kp in KP
    }  # 20: 6.0, 8.0, 8.5; 25: 6.5, 7.0, 8.5, 9.0; 30: 7.0, 7.5
    x, median = line(ax, "median over seeds and roll.kd")
    np.testing.assert_array_equal(x, KP)
    np.testing.assert_allclose(median, [np.median(expect[kp]) for kp in KP])
    np.testing.assert_allclose(median, [8.0, 7.75, 7.25])
    (band,) = ax.collections
    vertices = band.get_paths()[0].vertices
    for kp in KP:
        ys = vertices[np.isclose(vertices[:, 0], kp), 1]
        assert ys.min() == pytest.approx(min(expect[kp])) and ys.max() == pytest.approx(max(expect[kp]))
    x_failed, _ = line(ax, "not ok (3 flights)")
    np.testing.assert_array_equal(np.sort(x_failed), [20.0, 30.0, 30.0])
    x_ok, y_ok = line(ax, "ok flight")
    assert len(x_ok) == 9 and sorted(y_ok) == sorted(v for kp in KP for v in expect[kp])
    assert "median over seeds and roll.kd" in fig.get_suptitle()


def test_a_level_where_every_flight_failed_is_a_gap(tmp_path: Path) -> None:
    failed = {(30.0, kd, s): "flipped" for kd in KD for s in SEEDS}
    write_csv(tmp_path / "results.csv", RESULT_HEAD + RESULT_FIGURES, sweep_rows(failed))
    spread = campaign.spread(campaign.read_sweep(tmp_path), "roll.kp", "roll_rms_error_deg")
    assert np.isnan(spread.median[2]) and np.isnan(spread.low[2]) and np.isnan(spread.high[2])
    np.testing.assert_allclose(spread.median[:2], [7.25, 7.75])
    written = campaign.write_campaign_figures(tmp_path, tmp_path, progress=lambda _: None)
    for path in written:
        check_png(path)


# --- sweep: heat map over two gains -----------------------------------------------------------


def test_heat_map_holds_the_medians_and_nan_where_all_failed(sweep_dir: Path) -> None:
    results = campaign.read_sweep(sweep_dir)
    x, y, grid = campaign.heat(results, "roll_rms_error_deg")
    np.testing.assert_array_equal(x, KP)
    np.testing.assert_array_equal(y, KD)
    expected = np.array(
        [
            [6.0, 6.75, 7.25],  # kd 4: (20, 4) has seed 0 only
            [8.25, 8.75, np.nan],  # kd 6: (30, 6) failed on both seeds
        ]
    )
    np.testing.assert_allclose(grid, expected, equal_nan=True)

    fig = campaign.figure_sweep_heatmap(results)
    maps = [ax for ax in fig.axes if ax.images]
    assert len(maps) == 3  # one per figure present
    image = np.ma.filled(maps[0].images[0].get_array().astype(float), np.nan)
    np.testing.assert_allclose(image, expected, equal_nan=True)
    texts = [t.get_text() for t in maps[0].texts]
    assert "7.25" in texts and "8.75" in texts and texts.count("failed") == 1
    hatched = [p for p in maps[0].patches if isinstance(p, Rectangle) and p.get_hatch()]
    assert [(p.get_x(), p.get_y()) for p in hatched] == [(1.5, 0.5)]  # the cell (kp 30, kd 6)
    assert maps[0].get_xlabel() == "roll.kp" and maps[0].get_ylabel() == "roll.kd"
    # The (25, 4) cell has one ok flight without a rise time and one with: its median is that one.
    _, _, rise = campaign.heat(results, "altitude_rise_time")
    assert rise[0, 1] == 1.0


def test_heat_map_title_says_what_else_it_is_the_median_over(tmp_path: Path) -> None:
    rows = sweep_rows()
    rows += [dict(row, **{"yaw.kp": 2.0}) for row in sweep_rows()]
    for row in rows[:12]:
        row["yaw.kp"] = 1.0
    write_csv(tmp_path / "results.csv", [*RESULT_HEAD, "yaw.kp", *RESULT_FIGURES], rows)
    results = campaign.read_sweep(tmp_path)
    assert results.swept == ("roll.kp", "roll.kd", "yaw.kp")
    fig = campaign.figure_sweep_heatmap(results)
    assert "median over seeds and yaw.kp" in fig.get_suptitle()
    lines: list[str] = []
    (tmp_path / "out").mkdir()
    written = campaign.write_campaign_figures(tmp_path, tmp_path / "out", progress=lines.append)
    names = ["sweep_heatmap_roll.kp_roll.kd.png", "sweep_roll.kp.png", "sweep_roll.kd.png", "sweep_yaw.kp.png"]
    assert [p.name for p in written] == names
    assert lines[0].startswith(f"read {tmp_path / 'results.csv'}: 24 flights, 18 ok; swept roll.kp, roll.kd, yaw.kp")


def test_a_one_gain_sweep_draws_only_the_line_figure_with_roll_peak(tmp_path: Path) -> None:
    rows = [
        {"flight": i, "index": i, "roll.kp": kp, "seed": 0, "status": "ok", "roll_peak_1_deg": kp / 2}
        for i, kp in enumerate(KP)
    ]
    write_csv(tmp_path / "results.csv", ["flight", "index", "roll.kp", "seed", "status", "roll_peak_1_deg"], rows)
    written = campaign.write_campaign_figures(tmp_path, tmp_path, progress=lambda _: None)
    assert [p.name for p in written] == ["sweep_roll.kp.png"]
    check_png(written[0])
    fig = campaign.figure_sweep_line(campaign.read_sweep(tmp_path), "roll.kp")
    (ax,) = panels(fig)
    assert ax.get_title() == "first roll peak (deg)"
    np.testing.assert_allclose(line(ax, "median over seeds")[1], [10.0, 12.5, 15.0])


# --- sweep: bad input -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("header", "rows", "message"),
    [
        (RESULT_HEAD + RESULT_FIGURES, [], r"results.csv: no flight in it \(an empty sweep\)"),
        (
            RESULT_HEAD + RESULT_FIGURES,
            [dict(r, status="crashed") for r in sweep_rows()[:3]] + [dict(sweep_rows()[3], status="timeout")],
            r"no flight is ok \(3 crashed, 1 timeout\): nothing to plot",
        ),
        (
            ["flight", "index", "seed", "status", "roll_rms_error_deg"],
            [{"flight": 0, "index": 0, "seed": 0, "status": "ok", "roll_rms_error_deg": 1.0}],
            r"no gain column \(altitude\|roll\|pitch\|yaw\.kp\|ki\|kd, position\.\* or camera\.\*\)",
        ),
        (
            RESULT_HEAD + RESULT_FIGURES,
            [r for r in sweep_rows() if r["roll.kp"] == 20.0 and r["roll.kd"] == 4.0],
            r"no gain takes more than one value \(roll.kp, roll.kd, altitude.kp\)",
        ),
        (
            RESULT_HEAD + RESULT_FIGURES,
            [dict(sweep_rows()[0], **{"roll.kp": "x"}), *sweep_rows()[1:]],
            r"line 2: roll.kp is 'x', not a number",
        ),
        (
            ["flight", "index", "roll.kp", "seed", "status", "real_time_factor"],
            [{"roll.kp": kp, "status": "ok", "real_time_factor": 3.0} for kp in KP],
            r"none of the figures roll_rms_error_deg, .*, roll_peak_1_deg is a column",
        ),
    ],
    ids=["empty", "no-ok-row", "no-gain-column", "nothing-swept", "bad-gain", "no-figure-column"],
)
def test_a_sweep_that_cannot_be_drawn_is_one_clear_error(
    tmp_path: Path, header: list[str], rows: list[dict[str, Any]], message: str
) -> None:
    write_csv(tmp_path / "results.csv", header, rows)
    with pytest.raises(CliError, match=message):
        campaign.write_campaign_figures(tmp_path, tmp_path, progress=lambda _: None)
    assert not list(tmp_path.glob("*.png"))


def test_a_directory_with_neither_csv_is_refused(tmp_path: Path) -> None:
    assert campaign.campaign_kind(tmp_path) is None
    with pytest.raises(CliError, match=r"holds neither trials\.csv .* nor results\.csv"):
        campaign.write_campaign_figures(tmp_path, tmp_path)


# --- tune -------------------------------------------------------------------------------------


def test_read_trials_in_trial_order(tune_dir: Path) -> None:
    trials = campaign.read_trials(tune_dir)
    np.testing.assert_array_equal(trials.trial, range(6))
    assert list(trials.gains) == ["roll.kp", "roll.kd"]
    assert math.isinf(trials.objective[2]) and list(trials.feasible) == [t[2] for t in TRIALS]
    assert list(trials.baseline) == [True, False, False, False, False, False]


def test_best_so_far_is_the_running_minimum_over_feasible_trials(tune_dir: Path) -> None:
    trials = campaign.read_trials(tune_dir)
    np.testing.assert_allclose(campaign.best_so_far(trials), [5.0, 5.0, 5.0, 4.5, 4.5, 3.0])  # not 4.0: infeasible
    write_csv(tune_dir / "trials.csv", TRIAL_HEAD, trial_rows([(0, 2.0, False), (1, 3.0, True), (2, 1.0, True)]))
    np.testing.assert_allclose(campaign.best_so_far(campaign.read_trials(tune_dir)), [np.nan, 3.0, 1.0])


def test_tune_history_marks_feasible_infeasible_baseline_and_best(tune_dir: Path) -> None:
    fig = campaign.figure_tune_history(campaign.read_trials(tune_dir))
    (ax,) = fig.axes
    x, y = line(ax, "best so far")
    np.testing.assert_array_equal(x, range(6))
    np.testing.assert_allclose(y, [5.0, 5.0, 5.0, 4.5, 4.5, 3.0])
    assert find(ax, "best so far").get_drawstyle() == "steps-post"
    np.testing.assert_array_equal(line(ax, "feasible trial")[0], [0, 3, 4, 5])
    np.testing.assert_array_equal(line(ax, "infeasible trial"), [[1], [4.0]])
    np.testing.assert_array_equal(line(ax, "no objective")[0], [2])  # drawn at the top of the axes
    np.testing.assert_array_equal(line(ax, "Table II"), [[0], [5.0]])
    np.testing.assert_array_equal(line(ax, "best trial"), [[5], [3.0]])
    assert "best 3 at trial 5, Table II 5" in ax.get_title()


def test_tune_gains_scatter_the_objective_against_each_gain(tune_dir: Path) -> None:
    trials = campaign.read_trials(tune_dir)
    fig = campaign.figure_tune_gains(trials)
    axes = panels(fig)
    assert [ax.get_xlabel() for ax in axes] == ["roll.kp", "roll.kd"]
    x, y = line(axes[0], "feasible trial")
    np.testing.assert_allclose(x, [25.0, 40.0, 45.0, 50.0])
    np.testing.assert_allclose(y, [5.0, 4.5, 6.0, 3.0])
    np.testing.assert_allclose(line(axes[1], "best trial")[0], [6.0 - 2.5])


def test_tune_writes_its_two_figures(tune_dir: Path, tmp_path: Path) -> None:
    lines: list[str] = []
    written = campaign.write_campaign_figures(tune_dir, tmp_path, progress=lines.append)
    assert [p.name for p in written] == ["tune_history.png", "tune_gains.png"]
    for path in written:
        check_png(path)
    assert lines[0] == f"read {tune_dir / 'trials.csv'}: 6 trials, searched roll.kp, roll.kd"
    assert lines[1].startswith("[1/2] tuning history -> ")


def test_tune_without_trials_or_columns_is_an_error(tmp_path: Path) -> None:
    write_csv(tmp_path / "trials.csv", TRIAL_HEAD, [])
    with pytest.raises(CliError, match=r"trials\.csv: no trial in it"):
        campaign.read_trials(tmp_path)
    write_csv(tmp_path / "trials.csv", ["index", "trial", "roll.kp"], [{"index": 0, "trial": 0, "roll.kp": 1}])
    with pytest.raises(CliError, match="no objective, feasible column: not a tune's trials"):
        campaign.read_trials(tmp_path)


# --- the verb ---------------------------------------------------------------------------------


def test_plot_main_takes_the_campaign_path_for_a_sweep(sweep_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert plot_cli.main(argparse.Namespace(dir=str(sweep_dir), out=None, namespace="")) == 0
    printed = capsys.readouterr().out.splitlines()
    names = ["sweep_heatmap_roll.kp_roll.kd.png", "sweep_roll.kp.png", "sweep_roll.kd.png"]
    for name in names:  # inside the sweep directory by default
        check_png(sweep_dir / name)
        assert str(sweep_dir / name) in printed


def test_quadsim_plot_parses_dir_and_out_for_a_tune(tune_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "figs"
    assert main(["plot", str(tune_dir), "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["tune_gains.png", "tune_history.png"]
    assert not list(tune_dir.glob("sweep_*.png"))  # trials.csv wins over the tune's results.csv


def test_quadsim_plot_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_csv(tmp_path / "results.csv", RESULT_HEAD + RESULT_FIGURES, [])
    assert main(["plot", str(tmp_path)]) == 2
    assert (
        capsys.readouterr().err.strip()
        == f"quadsim plot: error: {tmp_path / 'results.csv'}: no flight in it (an empty sweep)"
    )
    with pytest.raises(CliError, match="--namespace is for a bag"):
        plot_cli.main(argparse.Namespace(dir=str(tmp_path), out=None, namespace="quad0"))
    (tmp_path / "results.csv").unlink()
    assert main(["plot", str(tmp_path)]) == 2  # neither CSV: read as a bag, which it is not
    assert "metadata.yaml" in capsys.readouterr().err


def test_a_sweep_of_the_position_loop_is_drawn_with_its_tracking_figures(tmp_path: Path) -> None:
    header = [
        "flight",
        "position.kp",
        "position.vel_kp",
        "seed",
        "status",
        "position_rms_error_m",
        "position_max_error_m",
    ]
    rows = [
        {
            "flight": str(i),
            "position.kp": kp,
            "position.vel_kp": kv,
            "seed": 0,
            "status": "ok",
            "position_rms_error_m": 0.001 * (i + 1),
            "position_max_error_m": 0.002 * (i + 1),
        }
        for i, (kp, kv) in enumerate([(0.8, 1.8), (0.8, 2.2), (0.95, 1.8), (0.95, 2.2)])
    ]
    write_csv(tmp_path / "results.csv", header, rows)
    results = campaign.read_sweep(tmp_path)
    assert results.swept == ("position.kp", "position.vel_kp")
    assert list(results.figures) == ["position_rms_error_m", "position_max_error_m"]
    assert results.figures["position_rms_error_m"].tolist() == pytest.approx([0.001, 0.002, 0.003, 0.004])


def test_a_localisation_sweep_is_drawn_against_the_camera_with_each_estimates_errors(tmp_path: Path) -> None:
    ape, rpe = "/vo/odom.ape_translation_rmse_m", "/vo/odom.rpe_translation_rmse_m"
    header = ["flight", "camera.width", "camera.colour_noise", "seed", "status", "roll_rms_error_deg", ape, rpe]
    header.insert(5, "/vo/odom.alignment")  # a text column of the same topic: no figure
    rows = [
        {"flight": str(i), "camera.width": w, "camera.colour_noise": n, "seed": 0, "status": "ok",
         "roll_rms_error_deg": 3.0, "/vo/odom.alignment": "se3", ape: 10.0 / w + n * 1e-3, rpe: 20.0 / w}
        for i, (w, n) in enumerate([(160, 0), (160, 8), (320, 0), (320, 8)])
    ]  # fmt: skip
    write_csv(tmp_path / "results.csv", header, rows)
    results = campaign.read_sweep(tmp_path)
    assert results.swept == ("camera.width", "camera.colour_noise")
    assert list(results.figures) == ["roll_rms_error_deg", ape, rpe]
    assert results.figures[ape].tolist() == pytest.approx([0.0625, 0.0705, 0.03125, 0.03925])
    fig = campaign.figure_sweep_line(results, "camera.width")
    titles = [ax.get_title() for ax in panels(fig)]
    assert "/vo/odom APE rms (m)" in titles and "/vo/odom RPE rms (m)" in titles
    x, y = line(panels(fig)[titles.index("/vo/odom APE rms (m)")], "median")
    assert x.tolist() == [160.0, 320.0] and y.tolist() == pytest.approx([0.0665, 0.03525])  # over the noise
    written = campaign.write_campaign_figures(tmp_path, tmp_path, progress=lambda _: None)
    assert [p.name for p in written] == [
        "sweep_heatmap_camera.width_camera.colour_noise.png",
        "sweep_camera.width.png",
        "sweep_camera.colour_noise.png",
    ]
