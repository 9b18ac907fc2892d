"""Tuning on Ray: Optuna proposes gains, each trial is flown as sweep flights, the best feasible trial wins.

Optuna's ask/tell over Ray tasks rather than Ray Tune: a trial is then exactly a sweep
flight (the same function, the same isolation, the same row), Ray does the scheduling and
the retries, and Optuna only samples. Trials are asked in batches of ``workers`` and told in
the order they were asked, so a sampler seed gives the same trials however the flights of
a batch finish. Table II's gains (and position.yaml's, for position.* names) are the first
trial when the search space holds them, so trials.csv always says how much better the result
is than the paper's gains.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quad_controller.gains import default_gains_path
from quad_controller.position_gains import default_position_gains_path
from quad_tools.errors import CliError

from .flights import FLIGHTS_PER_WORKER, fly_point
from .gains import file_values, write_gains, write_position_gains
from .progress import Progress, end_line, terminal_say
from .runner import RESULTS, RETRIES, read_results, start_ray, write_results
from .spec import POSITION_NAMES, Point
from .tune_spec import Tune

TRIALS = "trials.csv"
TRIAL_COLUMNS = ("index", "trial", "objective", "feasible", "baseline", "statuses")
BEST = "best_gains.yaml"
BEST_POSITION = "best_position_gains.yaml"  # written when the search space has position.* names


@dataclass(frozen=True)
class Best:
    trial: int
    gains: dict[str, float]
    objective: float
    baseline: float | None  # Table II's objective, when it was a trial


def table_two(names: list[str]) -> dict[str, float]:
    """Table II's value of each gain (config/controller/pid.yaml), position.yaml's of each position.* name.

    The values are the files' own, in their units (position.max_tilt in deg), as a search space has them.
    """
    pid = file_values([n for n in names if n not in POSITION_NAMES], base=default_gains_path())
    position = file_values([n for n in names if n in POSITION_NAMES], base=default_position_gains_path())
    return {name: (pid | position)[name] for name in names}


def run_tune(
    tune: Tune,
    *,
    out: Path,
    trials: int,
    workers: int,
    address: str | None = None,
    sampler_seed: int = 0,
    resume: bool = False,
    say: Callable[[str], None] = lambda line: print(line, file=sys.stderr, flush=True),
    progress: Callable[[str], None] = terminal_say,
) -> Best:
    """Fly ``trials`` trials into ``out``; write trials.csv, results.csv and best_gains.yaml (and
    best_position_gains.yaml for position.* names); the best."""
    import optuna
    from optuna.distributions import BaseDistribution, FloatDistribution

    out.mkdir(parents=True, exist_ok=True)
    if (out / TRIALS).exists() and not resume:
        raise CliError(f"{out / TRIALS} exists already: --resume to fly the trials still missing, or another --out")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=sampler_seed)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    space: dict[str, BaseDistribution] = {
        n: FloatDistribution(r.low, r.high, log=r.log) for n, r in tune.search.items()
    }
    baseline = table_two(list(tune.search))
    inside = all(r.low <= baseline[n] <= r.high for n, r in tune.search.items())
    seeds = list(tune.base.seeds)
    rows, flights = restore(study, tune, out, space) if resume else ([], [])
    if inside and not rows:
        study.enqueue_trial(baseline)
    if len(rows) >= trials:
        say(f"every one of the {trials} trials is in {out / TRIALS} already")
        return _best(tune, rows, out)
    ray = start_ray(workers, address)
    try:
        task = ray.remote(num_cpus=1, max_retries=RETRIES, max_calls=FLIGHTS_PER_WORKER)(fly_point)
        say(f"tune: {trials - len(rows)} trials of {len(seeds)} flight(s) on {workers if address is None else address}")
        bar = Progress(trials - len(rows))
        while len(rows) < trials:
            batch = [study.ask(space) for _ in range(min(workers, trials - len(rows)))]
            jobs = []
            for trial in batch:
                points = [Point(trial.number * len(seeds) + i, dict(trial.params), s) for i, s in enumerate(seeds)]
                jobs.append((trial, points, [task.remote(tune.base, p, out) for p in points]))
            for trial, points, refs in jobs:
                done = [_row(ray, ref, point) for ref, point in zip(refs, points, strict=True)]
                objective, constraints = tune.score(done)
                for key, value in zip(["status", *tune.constraints], constraints, strict=True):
                    trial.set_constraint(key, value)  # <= 0 is feasible; TPE learns from both
                study.tell(trial, objective)
                flights += done
                row = {"trial": trial.number, **trial.params, "objective": objective}
                row |= {"feasible": all(c <= 0 for c in constraints), "baseline": inside and trial.number == 0}
                row |= {"statuses": " ".join(str(d.get("status")) for d in done), "index": trial.number}
                rows.append(row)
                write_results(out / TRIALS, rows, list(tune.search), first=TRIAL_COLUMNS)
                write_results(out / RESULTS, flights, list(tune.search))
                best = min((r["objective"] for r in rows if r["feasible"]), default=math.inf)
                bar.finished(ok=bool(row["feasible"]))
                progress(bar.line(extra=f"trial {trial.number}: {objective:.4g}, best so far {best:.4g}"))
        end_line(progress)
    finally:
        ray.shutdown()
    return _best(tune, rows, out)


def _best(tune: Tune, rows: list[dict[str, Any]], out: Path) -> Best:
    feasible = [r for r in rows if r["feasible"] and math.isfinite(r["objective"])]
    if not feasible:
        raise CliError(f"no trial met the constraints and flew ok: see {out / TRIALS}")
    winner = min(feasible, key=lambda r: (r["objective"], r["trial"]))
    gains = {name: float(winner[name]) for name in tune.search}
    point = Point(int(winner["trial"]), gains, 0)
    write_gains(out / BEST, point.pid_gains)
    if point.position_gains:
        write_position_gains(out / BEST_POSITION, point.position_gains)
    base = rows[0]["objective"] if rows[0]["baseline"] else None
    return Best(int(winner["trial"]), gains, float(winner["objective"]), base)


def restore(
    study: Any, tune: Tune, out: Path, space: dict[str, Any]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The trials of an earlier run (trials.csv) told to ``study`` again; (their rows, their flights).

    A trial's objective and constraints are scored again from its flights in results.csv, the
    way they were scored when it was flown. Flights of a trial that never reached trials.csv
    (stopped mid-batch) are dropped: that trial is asked and flown anew.
    """
    import optuna

    seeds = len(tune.base.seeds)
    by_index = {int(f["index"]): f for f in read_results(out / RESULTS)}
    rows: list[dict[str, Any]] = []
    flights: list[dict[str, Any]] = []
    for n, earlier in enumerate(sorted(read_results(out / TRIALS), key=lambda r: int(r["trial"]))):
        if int(earlier["trial"]) != n:
            raise CliError(f"{out / TRIALS}: trial {n} is missing: this directory cannot be resumed")
        mine = [by_index.get(n * seeds + i) for i in range(seeds)]
        if any(f is None for f in mine):
            raise CliError(f"{out / RESULTS}: a flight of trial {n} is missing: this directory cannot be resumed")
        done = [f for f in mine if f is not None]
        params = {name: float(earlier[name]) for name in tune.search}
        objective, constraints = tune.score(done)
        names = ["status", *tune.constraints]
        study.add_trial(
            optuna.trial.create_trial(
                params=params, distributions=space, value=objective,
                constraints=dict(zip(names, constraints, strict=True)),
            )
        )  # fmt: skip
        rows.append(
            earlier | params | {"trial": n, "index": n, "objective": objective,
                                "feasible": all(c <= 0 for c in constraints), "baseline": earlier["baseline"] == "True"}
        )  # fmt: skip
        flights += done
    return rows, flights


def _row(ray: Any, ref: Any, point: Point) -> dict[str, Any]:
    try:
        return dict(ray.get(ref))
    except Exception as exc:  # noqa: BLE001 - a flight that failed every retry is a row, and an infeasible trial
        return {"flight": point.name, "index": point.index, **point.gains, "seed": point.seed,
                "status": "worker_failed", "error": f"{type(exc).__name__}: {exc}"[:300]}  # fmt: skip
