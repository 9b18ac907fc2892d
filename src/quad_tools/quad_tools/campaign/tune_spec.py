"""A tuning SPEC: the sweep's file with a search space, an objective and constraints instead of a grid.

    scenario: paper
    duration: 3
    search:                              # gains by the pid_node (or position_node) names, each a range
      roll.kp: {low: 10, high: 60}
      roll.kd: {low: 1, high: 15, log: true}
    objective: roll_rms_error_deg        # a summary figure to minimise, or {figure: weight, ...}
    constraints:                         # optional; a flight whose status is not ok never counts
      altitude_overshoot_percent: {max: 10}
    seeds: [0]                           # each trial flies once per seed; the objective is their mean

Read by load_tune with the same one-line errors as load_sweep.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from quad_msgs_bridge.errors import excerpt
from quad_tools.errors import CliError
from quad_tools.flight.summary import Summary

from .spec import CAMPAIGN_NAMES, Sweep, allowed_gains, check_top_keys, read_spec, sweep_from_mapping

TUNE_KEYS = ("scenario", "duration", "fly", "search", "objective", "constraints", "seeds", "record")
# What an objective or a constraint may name: the scalar figures of a flight's summary.
FIGURES = tuple(
    f.name
    for f in fields(Summary)
    if f.type in ("float", "int", "float | None", "int | None") and f.name != "wall_time"
) + tuple(f"roll_peak_{i}_deg" for i in range(1, 5))


@dataclass(frozen=True)
class Range:
    low: float
    high: float
    log: bool = False


@dataclass(frozen=True)
class Bound:
    min: float | None = None
    max: float | None = None

    def violation(self, value: float) -> float:
        """How far ``value`` is outside (<= 0 inside), as Optuna's constraints want it."""
        over = value - self.max if self.max is not None else -math.inf
        under = self.min - value if self.min is not None else -math.inf
        return max(over, under, -1.0)


@dataclass(frozen=True)
class Tune:
    base: Sweep  # scenario, duration, fly options, seeds, record; its grid is empty
    search: Mapping[str, Range]
    objective: Mapping[str, float]  # figure -> weight, minimised
    constraints: Mapping[str, Bound] = field(default_factory=dict)

    def score(self, rows: Sequence[Mapping[str, Any]]) -> tuple[float, list[float]]:
        """(the objective: the mean over the trial's flights, its constraint values: <= 0 is feasible)."""
        ok = all(row.get("status") == "ok" for row in rows)
        values = []
        for row in rows:
            figures = [_number(row.get(name)) for name in self.objective]
            values.append(sum(w * v for w, v in zip(self.objective.values(), figures, strict=True)))
        objective = sum(values) / len(values) if ok and all(map(math.isfinite, values)) else math.inf
        bounds = [
            max(bound.violation(_number(row.get(name))) for row in rows) if ok else 1.0
            for name, bound in self.constraints.items()
        ]
        return objective, [0.0 if ok else 1.0, *bounds]


def _number(value: Any) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return math.inf  # a figure the flight could not measure counts as the worst
    return number if math.isfinite(number) else math.inf


def load_tune(path: str | Path, *, fly_options: Sequence[str]) -> Tune:
    return tune_from_mapping(read_spec(path), source=str(path), fly_options=fly_options)


def tune_from_mapping(data: Any, *, source: str, fly_options: Sequence[str]) -> Tune:
    data = check_top_keys(data, TUNE_KEYS, source)
    search = _search(data.get("search"), source)
    # The rest is a sweep's: checked by the same code, with a stand-in grid.
    base_data = {k: v for k, v in data.items() if k in ("scenario", "duration", "fly", "seeds", "record")}
    base = sweep_from_mapping(
        {**base_data, "grid": {name: [r.low] for name, r in search.items()}}, source=source, fly_options=fly_options
    )
    return Tune(
        base=Sweep(base.scenario, base.duration, base.fly, {}, base.seeds, base.record, source=source),
        search=search,
        objective=_objective(data.get("objective"), source),
        constraints=_constraints(data.get("constraints") or {}, source),
    )


def _finite(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def _search(search: Any, source: str) -> dict[str, Range]:
    if not isinstance(search, Mapping) or not search:
        raise CliError(f"{source}: search: expected gain names with ranges, e.g. roll.kp: {{low: 10, high: 60}}")
    out = {}
    for name, spec in search.items():
        if name not in CAMPAIGN_NAMES:
            raise CliError(f"{source}: search: unknown gain {name!r} ({allowed_gains()})")
        if not isinstance(spec, Mapping) or set(spec) - {"low", "high", "log"} or not {"low", "high"} <= set(spec):
            raise CliError(f"{source}: search: {name}: expected {{low: L, high: H}} and optionally log: true")
        low, high, log = spec["low"], spec["high"], spec.get("log", False)
        if not (_finite(low) and _finite(high)) or low < 0 or not low < high:
            raise CliError(f"{source}: search: {name}: expected 0 <= low < high, got low {low!r}, high {high!r}")
        if not isinstance(log, bool) or (log and low <= 0):
            raise CliError(f"{source}: search: {name}: log: expected true or false, and low > 0 when true")
        out[str(name)] = Range(float(low), float(high), log)
    return out


def _objective(objective: Any, source: str) -> dict[str, float]:
    if isinstance(objective, str):
        objective = {objective: 1.0}
    if not isinstance(objective, Mapping) or not objective:
        raise CliError(f"{source}: objective: expected a summary figure, or {{figure: weight, ...}}")
    out = {}
    for name, weight in objective.items():
        if name not in FIGURES:
            raise CliError(f"{source}: objective: unknown figure {name!r} (allowed: {', '.join(FIGURES)})")
        if not _finite(weight) or weight == 0:
            raise CliError(
                f"{source}: objective: {name}: a weight is a finite number other than 0, got {excerpt(weight)}"
            )
        out[str(name)] = float(weight)
    return out


def _constraints(constraints: Any, source: str) -> dict[str, Bound]:
    if not isinstance(constraints, Mapping):
        raise CliError(f"{source}: constraints: expected {{figure: {{max: M}}, ...}}")
    out = {}
    for name, spec in constraints.items():
        if name not in FIGURES:
            raise CliError(f"{source}: constraints: unknown figure {name!r} (allowed: {', '.join(FIGURES)})")
        if not isinstance(spec, Mapping) or not spec or set(spec) - {"min", "max"}:
            raise CliError(f"{source}: constraints: {name}: expected {{min: A}}, {{max: B}} or both")
        for key, value in spec.items():
            if not _finite(value):
                raise CliError(f"{source}: constraints: {name}: {key} must be a finite number, got {excerpt(value)}")
        bound = Bound(spec.get("min"), spec.get("max"))
        if bound.min is not None and bound.max is not None and not bound.min <= bound.max:
            raise CliError(f"{source}: constraints: {name}: min {bound.min} > max {bound.max}")
        out[str(name)] = bound
    return out
