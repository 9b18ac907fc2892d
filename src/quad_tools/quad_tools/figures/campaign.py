"""The figures of a campaign (``quadsim plot DIR`` on a sweep or tune directory): what a designer looks at.

A sweep (results.csv): each designer figure against one swept gain, the median over the
seeds (and over any other swept gains) with the min-max spread as a band, and a heat map of
the medians over the first two swept gains. A tune (trials.csv): the objective per trial
with the best so far, and the objective against each searched gain. Only the CSV files are
read. A flight that is not ``ok`` carries no figure: it is a hatched cell or a red cross at
the foot of a panel, never a crash. Drawn as figures/paper.py draws: plain Figures on Agg.
"""

from __future__ import annotations

import csv
import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.transforms import blended_transform_factory

from quad_tools.campaign.runner import RESULTS
from quad_tools.campaign.spec import AXES, SWEEP_NAMES, TERMS
from quad_tools.campaign.tuner import TRIALS
from quad_tools.errors import CliError
from quad_tools.figures.paper import COMMAND, ESTIMATE, MEASURED, new_figure, paper_style, save

# The summary figures a designer reads first, with their axis labels; each is drawn when it is a column.
SWEEP_FIGURES = (
    ("roll_rms_error_deg", "roll rms error (deg)"),
    ("altitude_overshoot_percent", "altitude overshoot (%)"),
    ("altitude_rise_time", "altitude rise time (s)"),
    ("roll_peak_1_deg", "first roll peak (deg)"),
)
# A mission's campaign: its tracking figures instead (results.csv has them as columns).
MISSION_FIGURES = (
    ("position_rms_error_m", "position rms error (m)"),
    ("position_max_error_m", "position max error (m)"),
    ("altitude_max_error_m", "altitude max error (m)"),
    ("waypoint_1_settling_s", "first waypoint's settling time (s)"),
)
LABELS = dict(SWEEP_FIGURES + MISSION_FIGURES)
# A scored estimate's figures (a sweep's eval:): columns "<topic>.<figure>", drawn for every topic.
ESTIMATE_FIGURES = (
    ("ape_translation_rmse_m", "APE rms (m)"),
    ("rpe_translation_rmse_m", "RPE rms (m)"),
)
GAIN_PATTERN = f"{'|'.join(AXES)}.{'|'.join(TERMS)}, position.* or camera.*"
FLIGHTS, FAILED = "0.55", COMMAND


@dataclass(frozen=True)
class SweepResults:
    """results.csv as columns: one entry per flight, in file order."""

    path: Path
    swept: tuple[str, ...]  # the gains that take more than one value, in column order
    gains: dict[str, np.ndarray]  # every gain column -> its value per flight
    ok: np.ndarray  # status == "ok", per flight
    figures: dict[str, np.ndarray]  # designer figure -> its value per flight; NaN if not ok or empty

    def levels(self, gain: str) -> np.ndarray:
        return np.unique(self.gains[gain])


@dataclass(frozen=True)
class Trials:
    """trials.csv as columns: one entry per trial, in trial order."""

    path: Path
    trial: np.ndarray  # int
    gains: dict[str, np.ndarray]  # searched gain -> its value per trial
    objective: np.ndarray  # inf (or NaN) when the trial has none
    feasible: np.ndarray
    baseline: np.ndarray  # Table II's trial


@dataclass(frozen=True)
class Spread:
    """One figure against one gain: per level, the median, min and max over the ok flights."""

    x: np.ndarray
    median: np.ndarray
    low: np.ndarray
    high: np.ndarray


# --- reading ----------------------------------------------------------------------------------


def _read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    try:
        with path.open(newline="") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            return list(reader.fieldnames or []), rows
    except OSError as exc:
        raise CliError(f"cannot read {path}: {exc.strerror}") from exc
    except csv.Error as exc:
        raise CliError(f"{path}: not a CSV file: {exc}") from exc


def _number(text: str | None) -> float:
    """A figure's cell: empty or not a number is NaN (a figure the flight did not have)."""
    try:
        return float(text) if text else math.nan
    except ValueError:
        return math.nan


def label(figure: str) -> str:
    """A figure's axis label: its own, or an estimate's figure under its topic ("/vo/odom APE rms (m)")."""
    if figure in LABELS:
        return LABELS[figure]
    topic, _, name = figure.rpartition(".")
    return f"{topic} {dict(ESTIMATE_FIGURES)[name]}"


def _column(path: Path, rows: list[dict[str, str]], name: str, kind: Callable[[str], float] = float) -> np.ndarray:
    """A column that must hold a number in every row (a gain, a trial number)."""
    values = []
    for line, row in enumerate(rows, start=2):
        try:
            values.append(kind(row.get(name) or ""))
        except ValueError:
            raise CliError(f"{path}: line {line}: {name} is {row.get(name)!r}, not a number") from None
    return np.array(values)


def _gain_names(path: Path, header: list[str]) -> list[str]:
    names = [c for c in header if c in SWEEP_NAMES]
    if not names:
        raise CliError(f"{path}: no gain column ({GAIN_PATTERN}): not a campaign's results")
    return names


def read_sweep(directory: Path) -> SweepResults:
    """DIR/results.csv; a CliError if it has no flight, no gain column, no swept gain or no ok flight."""
    path = directory / RESULTS
    header, rows = _read_csv(path)
    if not rows:
        raise CliError(f"{path}: no flight in it (an empty sweep)")
    names = _gain_names(path, header)
    gains = {name: _column(path, rows, name) for name in names}
    swept = tuple(name for name in names if len(np.unique(gains[name])) > 1)
    if not swept:
        raise CliError(f"{path}: no gain takes more than one value ({', '.join(names)}): nothing to plot against")
    status = [row.get("status") or "no status" for row in rows]
    ok = np.array([s == "ok" for s in status])
    if not ok.any():
        counts = ", ".join(f"{n} {s}" for s, n in Counter(status).most_common())
        raise CliError(f"{path}: no flight is ok ({counts}): nothing to plot")
    mission = any(row.get("position_rms_error_m") for row in rows)  # a mission's flights: its tracking
    wanted = MISSION_FIGURES if mission else SWEEP_FIGURES
    present = [name for name, _ in wanted if name in header]
    present += [c for c in header for figure, _ in ESTIMATE_FIGURES if c.endswith("." + figure)]
    if not present:
        raise CliError(f"{path}: none of the figures {', '.join(name for name, _ in wanted)} is a column")
    figures = {name: np.where(ok, [_number(row.get(name)) for row in rows], np.nan) for name in present}
    return SweepResults(path, swept, gains, ok, figures)


def read_trials(directory: Path) -> Trials:
    """DIR/trials.csv in trial order; a CliError if it has no trial or lacks a column."""
    path = directory / TRIALS
    header, rows = _read_csv(path)
    if not rows:
        raise CliError(f"{path}: no trial in it")
    missing = [c for c in ("trial", "objective", "feasible") if c not in header]
    if missing:
        raise CliError(f"{path}: no {', '.join(missing)} column: not a tune's trials")
    names = _gain_names(path, header)
    trial = _column(path, rows, "trial", int)
    order = np.argsort(trial, kind="stable")
    return Trials(
        path,
        trial[order],
        {name: _column(path, rows, name)[order] for name in names},
        np.array([_number(row.get("objective")) for row in rows])[order],
        np.array([row.get("feasible") == "True" for row in rows])[order],
        np.array([row.get("baseline") == "True" for row in rows])[order],
    )


# --- the numbers drawn ------------------------------------------------------------------------


def spread(results: SweepResults, gain: str, figure: str) -> Spread:
    """Per level of ``gain``: median, min and max of ``figure`` over its ok flights (NaN if none)."""
    x = results.levels(gain)
    values = results.figures[figure]
    stats = np.full((len(x), 3), np.nan)
    for i, level in enumerate(x):
        v = values[(results.gains[gain] == level) & np.isfinite(values)]
        if len(v):
            stats[i] = np.median(v), v.min(), v.max()
    return Spread(x, stats[:, 0], stats[:, 1], stats[:, 2])


def heat(results: SweepResults, figure: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(levels of the 1st swept gain, levels of the 2nd, medians[j, i]): NaN where no ok flight has it."""
    g1, g2 = results.swept[:2]
    x, y = results.levels(g1), results.levels(g2)
    values = results.figures[figure]
    grid = np.full((len(y), len(x)), np.nan)
    for j, b in enumerate(y):
        for i, a in enumerate(x):
            v = values[(results.gains[g1] == a) & (results.gains[g2] == b) & np.isfinite(values)]
            if len(v):
                grid[j, i] = np.median(v)
    return x, y, grid


def best_so_far(trials: Trials) -> np.ndarray:
    """The running minimum of the objective over the feasible trials; NaN before the first."""
    value = np.where(trials.feasible & np.isfinite(trials.objective), trials.objective, np.inf)
    best = np.minimum.accumulate(value)
    return np.where(np.isfinite(best), best, np.nan)


# --- drawing ----------------------------------------------------------------------------------


def _panels(fig: Figure, n: int, *, columns: int = 2) -> list[Axes]:
    cols = min(n, columns)
    rows = math.ceil(n / cols)
    axes = list(fig.subplots(rows, cols, squeeze=False).ravel())
    for ax in axes[n:]:
        ax.set_visible(False)
    return axes[:n]


def _size(n: int, *, columns: int = 2) -> tuple[float, float]:
    if n == 1:
        return 5.0, 3.6
    cols = min(n, columns)
    return 3.6 * cols, 2.8 * math.ceil(n / cols) + 0.4


def _source(path: Path) -> str:
    """The campaign a figure comes from, for its title: the directory's name."""
    return path.resolve().parent.name


def _over(gains: Sequence[str]) -> str:
    """What a median is over: "seeds", "seeds and roll.kd", "seeds, roll.kd and yaw.kp"."""
    return "seeds" + "".join(f", {g}" for g in gains[:-1]) + (f" and {gains[-1]}" if gains else "")


def _ticks(ax: Axes, x: np.ndarray) -> None:
    if len(x) <= 10:
        ax.set_xticks(x, [f"{v:g}" for v in x])


def figure_sweep_line(results: SweepResults, gain: str) -> Figure:
    """A panel per designer figure against ``gain``: median line, min-max band, every flight, failures."""
    over = _over([g for g in results.swept if g != gain])
    names = list(results.figures)
    with paper_style():
        fig = new_figure(*_size(len(names)))
        for k, (ax, name) in enumerate(zip(_panels(fig, len(names)), names, strict=True)):
            s = spread(results, gain, name)
            values, x = results.figures[name], results.gains[gain]
            has = np.isfinite(values)
            ax.fill_between(s.x, s.low, s.high, color=MEASURED, alpha=0.2, lw=0, label="min–max")
            ax.plot(s.x, s.median, color=MEASURED, marker="o", ms=3.5, label=f"median over {over}")
            ax.plot(x[has], values[has], ls="none", marker=".", ms=3, color=FLIGHTS, label="ok flight")
            failed = x[~results.ok]
            if len(failed):
                ax.plot(
                    failed,
                    np.full(len(failed), 0.04),
                    transform=blended_transform_factory(ax.transData, ax.transAxes),  # y 0.04: the foot
                    ls="none",
                    marker="x",
                    color=FAILED,
                    label=f"not ok ({len(failed)} flight{'s' * (len(failed) > 1)})",
                )
            if not has.any():
                ax.text(0.5, 0.5, "no value in any ok flight", transform=ax.transAxes, ha="center", va="center")
            _ticks(ax, s.x)
            ax.set_title(label(name))
            ax.set_xlabel(gain)
            ax.set_ylabel(label(name))
            ax.margins(y=0.12)  # room at the foot for the crosses of failed flights
            ax.grid(True)
            if k == 0:  # the same marks in every panel: one legend, under them all
                fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncols=4)
        fig.suptitle(f"Sweep of {gain}: median over {over}, band min–max ({_source(results.path)})", fontsize=10)
    return fig


def figure_sweep_heatmap(results: SweepResults) -> Figure:
    """A heat map per designer figure over the first two swept gains; a hatched cell has no value."""
    g1, g2 = results.swept[:2]
    over = _over(results.swept[2:])
    names = list(results.figures)
    with paper_style():
        fig = new_figure(*_size(len(names)))
        for ax, name in zip(_panels(fig, len(names)), names, strict=True):
            x, y, grid = heat(results, name)
            finite = grid[np.isfinite(grid)]
            low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
            image = ax.imshow(
                np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap="viridis", vmin=low, vmax=high
            )
            for j in range(len(y)):
                for i in range(len(x)):
                    cell = (results.gains[g1] == x[i]) & (results.gains[g2] == y[j])
                    if np.isfinite(grid[j, i]):
                        bright = (grid[j, i] - low) / (high - low) > 0.5 if high > low else True
                        shade = "k" if bright else "w"  # viridis is dark at the low end
                        ax.text(i, j, f"{grid[j, i]:.3g}", ha="center", va="center", color=shade, fontsize=7)
                        continue
                    ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, fill=False, hatch="///", ec="0.6", lw=0))
                    why = "no value" if results.ok[cell].any() else "failed" if cell.any() else "not flown"
                    ax.text(i, j, why, ha="center", va="center", color=FAILED, fontsize=7)
            ax.set_xticks(range(len(x)), [f"{v:g}" for v in x])
            ax.set_yticks(range(len(y)), [f"{v:g}" for v in y])
            ax.set_xlabel(g1)
            ax.set_ylabel(g2)
            ax.set_title(label(name))
            fig.colorbar(image, ax=ax)
        fig.suptitle(
            f"Over {g1} and {g2}: median over {over}; hatched: no value ({_source(results.path)})", fontsize=10
        )
    return fig


def _mark_trials(ax: Axes, trials: Trials, x: np.ndarray, *, best: int | None) -> None:
    """Feasible dots, infeasible crosses, triangles at the top for no objective, Table II ringed, best starred."""
    obj, has = trials.objective, np.isfinite(trials.objective)
    good, bad = trials.feasible & has, ~trials.feasible & has
    ax.plot(x[good], obj[good], ls="none", marker="o", ms=4, color=MEASURED, label="feasible trial")
    if bad.any():
        ax.plot(x[bad], obj[bad], ls="none", marker="x", ms=5, color=FAILED, label="infeasible trial")
    if (~has).any():
        top = blended_transform_factory(ax.transData, ax.transAxes)
        n = int((~has).sum())
        ax.plot(
            x[~has],
            np.full(n, 0.96),
            transform=top,
            ls="none",
            marker="^",
            ms=5,
            mfc="none",
            color=FAILED,
            label="no objective (at the top)",
        )
        ax.margins(y=0.12)  # the top band is theirs
    base = trials.baseline & has
    if base.any():
        ax.plot(x[base], obj[base], ls="none", marker="o", ms=10, mfc="none", mec=ESTIMATE, mew=1.3, label="Table II")
    if best is not None:
        ax.plot(x[best], obj[best], ls="none", marker="*", ms=11, color="gold", mec="k", mew=0.5, label="best trial")


def _best_index(trials: Trials) -> int | None:
    value = np.where(trials.feasible & np.isfinite(trials.objective), trials.objective, np.inf)
    return int(np.argmin(value)) if np.isfinite(value).any() else None


def figure_tune_history(trials: Trials) -> Figure:
    """The objective per trial, the best so far as a step line, Table II's trial ringed."""
    best = _best_index(trials)
    x = trials.trial.astype(float)
    with paper_style():
        fig = new_figure(7.0, 3.6)
        ax = fig.subplots()
        _mark_trials(ax, trials, x, best=best)
        ax.plot(x, best_so_far(trials), color="k", drawstyle="steps-post", label="best so far")
        base = trials.baseline & np.isfinite(trials.objective)
        if base.any():
            ax.axhline(float(trials.objective[base][0]), color=ESTIMATE, ls="--", lw=0.7)
        ax.set_xlabel("trial")
        ax.set_ylabel("objective (lower is better)")
        ax.grid(True)
        fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper")
        verdict = "no feasible trial"
        if best is not None:
            verdict = f"best {trials.objective[best]:.4g} at trial {trials.trial[best]}"
            if base.any():
                verdict += f", Table II {trials.objective[base][0]:.4g}"
        ax.set_title(f"{len(x)} trials, {int(trials.feasible.sum())} feasible; {verdict}")
        fig.suptitle(f"Tuning history ({_source(trials.path)})", fontsize=10)
    return fig


def figure_tune_gains(trials: Trials) -> Figure:
    """A panel per searched gain: the objective of every trial against the gain's value."""
    best = _best_index(trials)
    names = list(trials.gains)
    with paper_style():
        fig = new_figure(*_size(len(names), columns=3))
        for k, (ax, name) in enumerate(zip(_panels(fig, len(names), columns=3), names, strict=True)):
            _mark_trials(ax, trials, trials.gains[name], best=best)
            ax.set_xlabel(name)
            ax.set_ylabel("objective")
            ax.set_title(f"objective against {name}")
            ax.grid(True)
            if k == 0:  # the same marks in every panel: one legend, under them all
                fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncols=5)
        fig.suptitle(f"Objective of each trial against the searched gains ({_source(trials.path)})", fontsize=10)
    return fig


# --- the verb ---------------------------------------------------------------------------------


def campaign_kind(directory: Path) -> str | None:
    """'tune' (trials.csv), 'sweep' (results.csv), or None (then DIR is a bag)."""
    if (directory / TRIALS).is_file():
        return "tune"
    if (directory / RESULTS).is_file():
        return "sweep"
    return None


Job = tuple[str, str, Callable[[], Figure]]


def _sweep_jobs(directory: Path, progress: Callable[[str], None]) -> list[Job]:
    results = read_sweep(directory)
    progress(
        f"read {results.path}: {len(results.ok)} flights, {int(results.ok.sum())} ok; swept {', '.join(results.swept)}"
    )
    jobs: list[Job] = []
    if len(results.swept) >= 2:
        g1, g2 = results.swept[:2]
        heat_map = partial(figure_sweep_heatmap, results)
        jobs.append((f"sweep_heatmap_{g1}_{g2}.png", f"heat map over {g1}, {g2}", heat_map))
    jobs += [(f"sweep_{g}.png", f"figures against {g}", partial(figure_sweep_line, results, g)) for g in results.swept]
    return jobs


def _tune_jobs(directory: Path, progress: Callable[[str], None]) -> list[Job]:
    trials = read_trials(directory)
    progress(f"read {trials.path}: {len(trials.trial)} trials, searched {', '.join(trials.gains)}")
    return [
        ("tune_history.png", "tuning history", partial(figure_tune_history, trials)),
        ("tune_gains.png", "objective against the gains", partial(figure_tune_gains, trials)),
    ]


def write_campaign_figures(directory: Path, out: Path, *, progress: Callable[[str], None] = print) -> list[Path]:
    """Write the figures of the sweep or tune in ``directory`` into ``out``; the paths written."""
    kind = campaign_kind(directory)
    if kind is None:
        raise CliError(f"{directory} holds neither {TRIALS} (a tune) nor {RESULTS} (a sweep)")
    jobs = (_tune_jobs if kind == "tune" else _sweep_jobs)(directory, progress)
    written = []
    for i, (name, what, build) in enumerate(jobs, start=1):
        progress(f"[{i}/{len(jobs)}] {what} -> {out / name}")
        written.append(save(build(), out / name))
    return written
