"""tune --resume: the trials of an earlier run told to a fresh study again, scored from their flights."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import optuna
import pytest
from optuna.distributions import FloatDistribution

from quad_controller.gains import load_gains
from quad_controller.position_gains import load_position_gains
from quad_tools.campaign.runner import RESULTS, write_results
from quad_tools.campaign.tune_spec import tune_from_mapping
from quad_tools.campaign.tuner import BEST, BEST_POSITION, TRIAL_COLUMNS, TRIALS, restore, run_tune
from quad_tools.cli.sweep import fly_option_names
from quad_tools.errors import CliError

TUNE = tune_from_mapping(
    {
        "search": {"roll.kp": {"low": 10, "high": 60}},
        "objective": "roll_rms_error_deg",
        "constraints": {"altitude_overshoot_percent": {"max": 10}},
        "seeds": [0, 1],
    },
    source="t.yaml",
    fly_options=fly_option_names(),
)
SPACE: dict[str, Any] = {"roll.kp": FloatDistribution(10, 60)}


def flight(index: int, rms: float, overshoot: float, status: str = "ok") -> dict[str, Any]:
    return {"flight": f"f{index}", "index": index, "status": status, "roll_rms_error_deg": rms,
            "altitude_overshoot_percent": overshoot}  # fmt: skip


def earlier_run(out: Path, flights: list[dict[str, Any]], trials: int = 2) -> None:
    rows = [
        {"index": 0, "trial": 0, "roll.kp": 25.0, "objective": 5.0, "feasible": True, "baseline": True},
        {"index": 1, "trial": 1, "roll.kp": 40.0, "objective": 4.0, "feasible": False, "baseline": False},
    ][:trials]
    write_results(out / TRIALS, rows, ["roll.kp"], first=TRIAL_COLUMNS)
    write_results(out / RESULTS, flights, ["roll.kp"])


def study() -> optuna.Study:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(direction="minimize")


def test_earlier_trials_are_told_again_with_their_objective_and_constraints(tmp_path: Path) -> None:
    # Trial 0 (two seeds) meets the bound, trial 1 overshoots 13 % on one flight; trial 2 was stopped mid-batch.
    flights = [flight(0, 5.0, 4.0), flight(1, 6.0, 5.0), flight(2, 4.0, 13.0), flight(3, 3.0, 2.0), flight(4, 1, 1)]
    earlier_run(tmp_path, flights)
    s = study()
    rows, kept = restore(s, TUNE, tmp_path, SPACE)
    assert [t.value for t in s.trials] == [5.5, 3.5]  # the mean over the seeds, scored again
    assert [t.params for t in s.trials] == [{"roll.kp": 25.0}, {"roll.kp": 40.0}]
    constraints = [t.system_attrs for t in s.trials]
    assert constraints[0]["constraints:altitude_overshoot_percent"] == -1.0  # inside (clipped at -1)
    assert constraints[1]["constraints:altitude_overshoot_percent"] == 3.0
    assert [(r["feasible"], r["baseline"]) for r in rows] == [(True, True), (False, False)]
    assert [int(f["index"]) for f in kept] == [0, 1, 2, 3]  # the stopped trial's flight is flown anew
    assert s.ask().number == 2


def test_a_trial_whose_flight_is_missing_cannot_be_resumed(tmp_path: Path) -> None:
    earlier_run(tmp_path, [flight(0, 5.0, 4.0), flight(1, 6.0, 5.0), flight(3, 3.0, 2.0)])
    with pytest.raises(CliError, match=r"results.csv: a flight of trial 1 is missing"):
        restore(study(), TUNE, tmp_path, SPACE)


def test_a_failed_flight_restores_as_an_infeasible_trial(tmp_path: Path) -> None:
    flights = [flight(0, 5.0, 4.0, "crashed"), flight(1, 6.0, 5.0)]
    earlier_run(tmp_path, flights, trials=1)
    s = study()
    rows, _ = restore(s, TUNE, tmp_path, SPACE)
    assert math.isinf(s.trials[0].value) and rows[0]["feasible"] is False  # type: ignore[arg-type]


def test_an_earlier_run_needs_resume(tmp_path: Path) -> None:
    earlier_run(tmp_path, [])
    with pytest.raises(CliError, match=r"trials.csv exists already: --resume"):
        run_tune(TUNE, out=tmp_path, trials=3, workers=1)


def test_a_finished_run_resumed_flies_nothing(tmp_path: Path) -> None:
    earlier_run(tmp_path, [flight(0, 5.0, 4.0), flight(1, 6.0, 5.0), flight(2, 4.0, 13.0), flight(3, 3.0, 2.0)])
    lines: list[str] = []
    best = run_tune(TUNE, out=tmp_path, trials=2, workers=1, resume=True, say=lines.append)
    assert lines == [f"every one of the 2 trials is in {tmp_path / TRIALS} already"]
    assert (best.trial, best.objective, best.baseline) == (0, 5.5, 5.5)  # trial 1 overshoots
    assert (tmp_path / "best_gains.yaml").exists()


def test_a_position_search_also_writes_best_position_gains(tmp_path: Path) -> None:
    tune = tune_from_mapping(
        {"scenario": "circle", "search": {"position.kp": {"low": 0.5, "high": 2}, "roll.kp": {"low": 10, "high": 60}},
         "objective": "position_rms_error_m"},
        source="t.yaml", fly_options=fly_option_names(),
    )  # fmt: skip
    trials = [
        {"index": 0, "trial": 0, "position.kp": 0.95, "roll.kp": 25.0, "objective": 5.0, "feasible": True,
         "baseline": True},
        {"index": 1, "trial": 1, "position.kp": 0.8, "roll.kp": 40.0, "objective": 4.0, "feasible": True,
         "baseline": False},
    ]  # fmt: skip
    write_results(tmp_path / TRIALS, trials, ["position.kp", "roll.kp"], first=TRIAL_COLUMNS)
    flights = [{"flight": f"f{i}", "index": i, "status": "ok", "position_rms_error_m": e} for i, e in [(0, 5), (1, 4)]]
    write_results(tmp_path / RESULTS, flights, ["position.kp", "roll.kp"])
    best = run_tune(tune, out=tmp_path, trials=2, workers=1, resume=True, say=lambda line: None)
    assert (best.trial, best.gains) == (1, {"position.kp": 0.8, "roll.kp": 40.0})
    assert load_gains(tmp_path / BEST).roll.kp == 40.0
    assert load_position_gains(tmp_path / BEST_POSITION).kp == 0.8  # fly --position-gains flies it again
