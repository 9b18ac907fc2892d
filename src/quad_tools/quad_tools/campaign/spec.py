"""A sweep as data: the SPEC file, read and checked before any flight starts.

    scenario: paper          # a name or a path, as fly takes it
    duration: 6              # s, optional
    fly: {sensors: adis16448, aero: none}   # optional: fly options by their long names
    grid:                    # the cartesian product of every list
      roll.kp: [20, 25, 30]  # controller gains by the pid_node parameter names
      roll.kd: [4, 6]        # (and position.kp ... by the position_node's, for a mission)
    seeds: [0, 1, 2]         # optional; each point flies once per seed
    record: false            # optional; true keeps each flight's bag
    eval: vo/odom            # optional: score this estimate (or {estimate: T, align: se3, frame: body},
                             # or a list of them) after each flight, as quadsim eval does

A grid may also sweep the camera of the fly: sensors suite (camera.width, at the suite's aspect
ratio; camera.colour_noise, levels; camera.depth_noise, m at 1 m): each flight then flies a copy
of that suite with the point's camera (campaign/sensors.py).

Every mistake is one CliError naming the key, raised by load_sweep, so a campaign never
starts half right.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from quad_controller.position_gains import PARAMETER_NAMES as POSITION_NAMES
from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.units import read_yaml
from quad_tools.errors import CliError
from quad_tools.trajectory.align import Alignment
from quad_tools.trajectory.scoring import Frame

_Choice = TypeVar("_Choice", Alignment, Frame)
AXES = ("altitude", "roll", "pitch", "yaw")
TERMS = ("kp", "ki", "kd")
GAIN_NAMES = tuple(f"{axis}.{term}" for axis in AXES for term in TERMS)
# What a grid or a search space may set: the pid_node's gains (pid.yaml) and the position_node's
# live gains (position.yaml, in that file's units: max_tilt in deg), position.kp ...
CAMPAIGN_NAMES = GAIN_NAMES + POSITION_NAMES
# What a grid may sweep besides the gains: the camera of the fly: sensors suite.
CAMERA_NAMES = ("camera.width", "camera.colour_noise", "camera.depth_noise")
SWEEP_NAMES = CAMPAIGN_NAMES + CAMERA_NAMES
TOP_KEYS = ("scenario", "duration", "fly", "grid", "seeds", "record", "eval")
EVAL_KEYS = ("estimate", "align", "frame")
# fly options a sweep sets for itself (and so refuses in fly:), with the reason.
OWN_OPTIONS = {
    "out": "each flight's directory is the sweep's",
    "gains": "the grid sets the gains",
    "position_gains": "the grid sets the gains, position.* included",
    "seed": "use seeds:",
    "scenario": "use scenario: at the top",
    "duration": "use duration: at the top",
    "no_record": "use record:",
    "no_plot": "a sweep draws no per-flight figures",
    "quiet": "a sweep's flights are always quiet",
    "isolated": "a sweep's flights are composed in their worker",
    "composed": "a sweep's flights are composed in their worker",
    "gui": "a sweep has no display",
    "realtime": "a sweep's flights are lockstep, so they are deterministic",
}


@dataclass(frozen=True)
class Point:
    """One flight of the sweep: its gains, its seed, and a name that is a directory."""

    index: int
    gains: Mapping[str, float]
    seed: int

    @property
    def pid_gains(self) -> dict[str, float]:
        """The gains of the pid_node's file (pid.yaml's form)."""
        return {k: v for k, v in self.gains.items() if k in GAIN_NAMES}

    @property
    def camera(self) -> dict[str, float]:
        """The camera of the point, by the grid's names (camera.width ...); none: the suite's as it is."""
        return {k: v for k, v in self.gains.items() if k in CAMERA_NAMES}

    @property
    def position_gains(self) -> dict[str, float]:
        """The gains of the position_node's file (position.yaml's form); none: that file as it is."""
        return {k: v for k, v in self.gains.items() if k in POSITION_NAMES}

    @property
    def name(self) -> str:
        values = "_".join(f"{k}={v:g}" for k, v in self.gains.items())
        return f"{self.index:04d}_{values}_seed={self.seed}" if values else f"{self.index:04d}_seed={self.seed}"


@dataclass(frozen=True)
class Scoring:
    """An estimate each flight's bag is scored on after the flight (quadsim eval's options)."""

    estimate: str  # the topic, relative to the vehicle's namespace
    align: Alignment = Alignment.NONE
    frame: Frame = Frame.BODY


@dataclass(frozen=True)
class Sweep:
    scenario: str
    duration: float | None
    fly: Mapping[str, Any]  # fly options by long name ("sensors", "aero", ...)
    grid: Mapping[str, Sequence[float]]  # gain name -> values, in the file's order
    seeds: Sequence[int] = (0,)
    record: bool = False
    source: str = field(default="<memory>", compare=False)
    eval: Sequence[Scoring] = ()

    def points(self) -> list[Point]:
        """The cartesian product of the grid, each point once per seed, in a fixed order."""
        names = list(self.grid)
        combos = itertools.product(*(self.grid[n] for n in names)) if names else [()]
        out: list[Point] = []
        for values in combos:
            for seed in self.seeds:
                out.append(Point(len(out), dict(zip(names, values, strict=True)), seed))
        return out

    def fly_argv(self, point: Point) -> list[str]:
        """``quadsim fly`` arguments of one flight, less --out and --gains (the flight adds those)."""
        argv = ["--scenario", self.scenario, "--seed", str(point.seed), "--quiet", "--no-plot"]
        if self.duration is not None:
            argv += ["--duration", f"{self.duration:g}"]
        if not self.record and not self.eval:  # a flight scored after it needs its bag until then
            argv.append("--no-record")
        for name, value in self.fly.items():
            flag = "--" + name.replace("_", "-")
            if value is True:
                argv.append(flag)
            elif value is not False and value is not None:
                argv += [flag, str(value)]
        return argv


def load_sweep(path: str | Path, *, fly_options: Sequence[str]) -> Sweep:
    """Read and check a SPEC file; ``fly_options`` are the fly verb's option names (argparse dests)."""
    return sweep_from_mapping(read_spec(path), source=str(path), fly_options=fly_options)


def read_spec(path: str | Path) -> Any:
    """A SPEC file's YAML; CliError naming the file when it cannot be read or parsed (the parameter
    files' reader: not UTF-8, invalid or too deeply nested YAML are each one line)."""
    try:
        return read_yaml(path, "SPEC")
    except ConfigError as exc:
        raise CliError(str(exc)) from None


def check_top_keys(data: Any, keys: Sequence[str], source: str) -> Mapping[str, Any]:
    """A SPEC's top level: a mapping with none but ``keys``; CliError naming the first stranger."""
    if not isinstance(data, Mapping):
        raise CliError(f"{source}: expected a mapping with the keys {', '.join(keys)}")
    unknown = sorted(str(k) for k in data if k not in keys)
    if unknown:
        raise CliError(f"{source}: unknown key {unknown[0]!r} (allowed: {', '.join(keys)})")
    return data


def sweep_from_mapping(data: Any, *, source: str, fly_options: Sequence[str]) -> Sweep:
    data = check_top_keys(data, TOP_KEYS, source)
    scenario = data.get("scenario", "paper")
    if not isinstance(scenario, str) or not scenario:
        raise CliError(f"{source}: scenario: expected a name or a path, got {excerpt(scenario)}")
    duration = data.get("duration")
    if duration is not None and not _positive(duration):
        raise CliError(f"{source}: duration: expected a number of seconds > 0, got {excerpt(duration)}")
    return Sweep(
        scenario=scenario,
        duration=None if duration is None else float(duration),
        fly=_fly_options(data.get("fly") or {}, source, fly_options),
        grid=_grid(data.get("grid"), source),
        seeds=_seeds(data.get("seeds", [0]), source),
        record=_flag(data.get("record", False), "record", source),
        source=source,
        eval=_scorings(data.get("eval"), source),
    )


def _positive(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def _grid(grid: Any, source: str) -> dict[str, list[float]]:
    if not isinstance(grid, Mapping) or not grid:
        raise CliError(f"{source}: grid: expected gain names with lists of values, e.g. roll.kp: [20, 25, 30]")
    out: dict[str, list[float]] = {}
    for name, values in grid.items():
        if name not in SWEEP_NAMES:
            raise CliError(
                f"{source}: grid: unknown gain {name!r} ({allowed_gains()}; the camera's: {', '.join(CAMERA_NAMES)})"
            )
        if not isinstance(values, list) or not values:
            raise CliError(f"{source}: grid: {name}: expected a non-empty list of values, got {excerpt(values)}")
        what = "a gain" if name in CAMPAIGN_NAMES else "a value"
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise CliError(f"{source}: grid: {name}: {what} is a finite number >= 0, got {excerpt(v)}")
            if name == "camera.width" and (v < 1 or not float(v).is_integer()):
                raise CliError(
                    f"{source}: grid: camera.width: a width is a whole number of pixels >= 1, got {excerpt(v)}"
                )
        if len(set(values)) != len(values):
            raise CliError(f"{source}: grid: {name}: a value appears twice in {values!r}")
        out[str(name)] = [float(v) for v in values]
    return out


def allowed_gains() -> str:
    """The names a grid or a search space may set, for an error message."""
    return f"the pid_node's: {', '.join(GAIN_NAMES)}; the position_node's: {', '.join(POSITION_NAMES)}"


def _seeds(seeds: Any, source: str) -> list[int]:
    if not isinstance(seeds, list) or not seeds:
        raise CliError(f"{source}: seeds: expected a non-empty list of integers, got {excerpt(seeds)}")
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise CliError(f"{source}: seeds: a seed is an integer >= 0, got {excerpt(s)}")
    if len(set(seeds)) != len(seeds):
        raise CliError(f"{source}: seeds: a seed appears twice in {seeds!r}")
    return list(seeds)


def _scorings(value: Any, source: str) -> tuple[Scoring, ...]:
    """eval: a topic, one {estimate, align, frame} mapping, or a list of either; none: ()."""
    if value is None:
        return ()
    items = value if isinstance(value, list) else [value]
    if not items:
        raise CliError(f"{source}: eval: expected an estimate topic, {{estimate: TOPIC, align: se3}} or a list of them")
    out: list[Scoring] = []
    for item in items:
        entry = {"estimate": item} if isinstance(item, str) else item
        if not isinstance(entry, Mapping):
            raise CliError(f"{source}: eval: expected a topic or {{estimate: TOPIC, ...}}, got {excerpt(item)}")
        unknown = sorted(str(k) for k in entry if k not in EVAL_KEYS)
        if unknown:
            raise CliError(f"{source}: eval: unknown key {unknown[0]!r} (allowed: {', '.join(EVAL_KEYS)})")
        topic = entry.get("estimate")
        if not isinstance(topic, str) or not topic.strip("/"):
            raise CliError(f"{source}: eval: estimate: expected a topic, got {excerpt(topic)}")
        out.append(
            Scoring(
                topic.strip("/"),
                _choice(entry.get("align", Alignment.NONE.value), Alignment, "align", source),
                _choice(entry.get("frame", Frame.BODY.value), Frame, "frame", source),
            )
        )
    topics = [s.estimate for s in out]
    if len(set(topics)) != len(topics):
        raise CliError(f"{source}: eval: an estimate appears twice in {topics!r}")
    return tuple(out)


def _choice(value: Any, kind: type[_Choice], key: str, source: str) -> _Choice:
    allowed = [c.value for c in kind]
    if value not in allowed:
        raise CliError(f"{source}: eval: {key}: expected one of {', '.join(allowed)}, got {excerpt(value)}")
    return kind(value)


def _flag(value: Any, key: str, source: str) -> bool:
    if not isinstance(value, bool):
        raise CliError(f"{source}: {key}: expected true or false, got {excerpt(value)}")
    return value


def _fly_options(options: Any, source: str, known: Sequence[str]) -> dict[str, Any]:
    if not isinstance(options, Mapping):
        raise CliError(f"{source}: fly: expected fly options by their long names, e.g. {{sensors: adis16448}}")
    out: dict[str, Any] = {}
    for name, value in options.items():
        dest = str(name).replace("-", "_")
        if dest in OWN_OPTIONS:
            raise CliError(f"{source}: fly: {name}: not in a sweep ({OWN_OPTIONS[dest]})")
        if dest not in known:
            raise CliError(f"{source}: fly: unknown option {name!r} (quadsim fly --help lists them)")
        if isinstance(value, (Mapping, list)):
            raise CliError(f"{source}: fly: {name}: expected one value, got {excerpt(value)}")
        out[dest] = value
    return out
