"""The tuning SPEC: search ranges, objective, constraints; how a trial's flights are scored."""

from __future__ import annotations

import math
from typing import Any

import pytest

from quad_tools.campaign.tune_spec import FIGURES, Bound, tune_from_mapping
from quad_tools.campaign.tuner import table_two
from quad_tools.cli.sweep import check_flight, fly_option_names
from quad_tools.errors import CliError

FLY = fly_option_names()
BASE: dict[str, Any] = {
    "scenario": "paper",
    "duration": 3,
    "search": {"roll.kp": {"low": 10, "high": 60}, "roll.kd": {"low": 1, "high": 15, "log": True}},
    "objective": "roll_rms_error_deg",
    "constraints": {"altitude_overshoot_percent": {"max": 10}},
    "seeds": [0, 1],
}


def tune(**changes: Any) -> Any:
    return tune_from_mapping(BASE | changes, source="t.yaml", fly_options=FLY)


def test_a_spec_reads_into_ranges_an_objective_and_bounds() -> None:
    t = tune()
    assert t.search["roll.kd"].log and (t.search["roll.kp"].low, t.search["roll.kp"].high) == (10.0, 60.0)
    assert dict(t.objective) == {"roll_rms_error_deg": 1.0}
    assert t.constraints["altitude_overshoot_percent"] == Bound(None, 10)
    assert (t.base.scenario, t.base.duration, list(t.base.seeds), dict(t.base.grid)) == ("paper", 3.0, [0, 1], {})


def test_a_trial_scores_the_mean_of_its_flights_and_its_constraints() -> None:
    t = tune(objective={"roll_rms_error_deg": 1.0, "altitude_overshoot_percent": 0.5})
    rows = [
        {"status": "ok", "roll_rms_error_deg": 6.0, "altitude_overshoot_percent": 4.0},
        {"status": "ok", "roll_rms_error_deg": 8.0, "altitude_overshoot_percent": 12.0},
    ]
    objective, constraints = t.score(rows)
    assert objective == pytest.approx((6.0 + 2.0 + 8.0 + 6.0) / 2)
    assert constraints == [0.0, 2.0]  # status ok; the worse flight is 2 % over the bound
    assert t.score(rows[:1])[1] == [0.0, -1.0]  # inside: feasible


def test_a_flight_that_is_not_ok_makes_the_trial_infeasible() -> None:
    objective, constraints = tune().score([{"status": "crash", "roll_rms_error_deg": 1.0}])
    assert objective == math.inf and constraints[0] == 1.0


def test_a_figure_a_flight_could_not_measure_counts_as_the_worst() -> None:
    objective, _ = tune().score([{"status": "ok", "roll_rms_error_deg": ""}])
    assert objective == math.inf


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"grid": {"roll.kp": [1]}}, r"unknown key 'grid'"),
        ({"search": {}}, r"search: expected gain names with ranges"),
        ({"search": {"roll.kx": {"low": 1, "high": 2}}}, r"search: unknown gain 'roll.kx'"),
        (
            {"search": {"position.x": {"low": 1, "high": 2}}},
            r"search: unknown gain 'position.x' \(the pid_node's: .*"
            r"; the position_node's: position.kp, .*, position.max_tilt\)$",
        ),
        ({"fly": {"position_gains": "x"}}, r"fly: position_gains: not in a sweep"),
        ({"search": {"roll.kp": {"low": 5, "high": 5}}}, r"search: roll.kp: expected 0 <= low < high"),
        ({"search": {"roll.kp": {"low": -1, "high": 5}}}, r"search: roll.kp: expected 0 <= low < high"),
        ({"search": {"roll.kp": {"low": 0, "high": 5, "log": True}}}, r"search: roll.kp: log: .* low > 0 when true"),
        ({"search": {"roll.kp": {"low": 1}}}, r"search: roll.kp: expected \{low: L, high: H\}"),
        ({"objective": "roll_rms"}, r"objective: unknown figure 'roll_rms'"),
        ({"objective": {"roll_rms_error_deg": 0}}, r"objective: roll_rms_error_deg: a weight is a finite number"),
        ({"constraints": {"overshoot": {"max": 1}}}, r"constraints: unknown figure 'overshoot'"),
        ({"constraints": {"steps": {"most": 1}}}, r"constraints: steps: expected \{min: A\}"),
        ({"constraints": {"steps": {"min": 5, "max": 1}}}, r"constraints: steps: min 5 > max 1"),
        ({"seeds": [-1]}, r"seeds: a seed is an integer >= 0"),
        ({"fly": {"gains": "x"}}, r"fly: gains: not in a sweep"),
    ],
)
def test_every_mistake_is_one_line_naming_the_key(changes: dict[str, Any], match: str) -> None:
    with pytest.raises(CliError, match=r"^t\.yaml: " + match):
        tune(**changes)


def test_the_figures_are_the_summarys_scalars() -> None:
    assert {"altitude_rise_time", "altitude_overshoot_percent", "roll_rms_error_deg", "roll_peak_1_deg"} <= set(FIGURES)
    assert "wall_time" not in FIGURES  # the machine's, not the flight's


def test_table_two_is_the_papers_gains() -> None:
    assert table_two(["roll.kp", "roll.kd", "altitude.kp"]) == {"roll.kp": 25.0, "roll.kd": 6.0, "altitude.kp": 16.0}


def test_the_search_takes_the_position_gains_and_their_baseline_is_position_yaml() -> None:
    t = tune(
        scenario="circle", search={"position.kp": {"low": 0.5, "high": 2}, "position.max_tilt": {"low": 15, "high": 30}}
    )
    assert list(t.search) == ["position.kp", "position.max_tilt"]
    assert table_two(list(t.search)) == {"position.kp": 0.95, "position.max_tilt": 25.0}  # the file's deg
    assert {"position_rms_error_m", "position_max_error_m", "path_length_m", "waypoints_settled"} <= set(FIGURES)


def test_a_position_range_is_checked_at_both_ends_before_any_trial() -> None:
    t = tune(scenario="circle", search={"position.max_tilt": {"low": 0, "high": 30}})
    with pytest.raises(CliError, match=r"^t\.yaml: search: position.max_tilt must be in \(0, 90\) deg, got 0 deg"):
        check_flight(t.base, gains={n: [r.low, r.high] for n, r in t.search.items()}, key="search")
