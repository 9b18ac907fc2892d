"""Property tests of the controller's file loaders (scenario.load_scenario, gains.load_gains).

Whatever a scenario or gains file holds, loading it either gives a finite, valid record or raises
quad_msgs_bridge's ConfigError whose message starts with the file and names the key; never another exception.
"""

from __future__ import annotations

import atexit
import copy
import itertools
import math
import re
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import configmutations
import pytest
import yaml
from configmutations import (
    NON_FINITE,
    Loc,
    check_error,
    dotted,
    fast,
    get,
    is_quantity,
    mentions,
    put,
    values,
    walk,
)
from hypothesis import assume, event, given
from hypothesis import strategies as st

from quad_controller.errors import ControllerError
from quad_controller.gains import ControllerGains, PIDGains, default_gains_path, load_gains
from quad_controller.scenario import CHANNELS, Scenario, load_scenario, scenario_path
from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.units import DIMENSIONS
from quad_msgs_bridge.vehicle import load_vehicle

FAST = fast(80)

WORKDIR = Path(tempfile.mkdtemp(prefix="config-properties-"))
atexit.register(shutil.rmtree, WORKDIR, ignore_errors=True)
VEHICLE = load_vehicle(default_vehicle())
GAIN_UNITS = ["1/s", "1/s^2", "1/s^3", "m s", "m/s^2", "rad s", "deg s", "rad/s^2", "deg/s^2"]
ALL_UNITS = sorted({unit for units in DIMENSIONS.values() for unit in units} | set(GAIN_UNITS))

# --- what a loaded record must satisfy -------------------------------------------------------------


def finite_float(value: Any) -> bool:
    return isinstance(value, float) and math.isfinite(value)


def check_gains(g: ControllerGains, path: Path) -> None:
    for channel in ("altitude", "roll", "pitch", "yaw"):
        pid = getattr(g, channel)
        assert isinstance(pid, PIDGains)
        for term in (pid.kp, pid.ki, pid.kd):
            assert finite_float(term) and term >= 0.0, (channel, pid)
        for limit in (pid.integral_limit, pid.output_limit):
            assert limit is None or (finite_float(limit) and limit > 0.0), (channel, pid)
    for angle in (g.max_tilt, g.max_tilt_compensation):
        assert finite_float(angle) and 0.0 < angle < math.pi / 2
    assert finite_float(g.filter_time_constant) and g.filter_time_constant > 0.0
    assert g.source == str(path)


def check_scenario(s: Scenario, path: Path) -> None:
    assert isinstance(s.name, str) and s.name
    assert len(s.initial_position) == 3 and all(finite_float(v) for v in s.initial_position)
    assert s.initial_position[2] >= 0.0
    assert s.rotor_speed in ("hover", "idle") or (finite_float(s.rotor_speed) and s.rotor_speed >= 0.0)
    assert finite_float(s.duration) and s.duration > 0.0
    for channel in CHANNELS:
        segments = getattr(s, channel)
        assert segments and segments[0].start == 0.0
        assert all(finite_float(seg.start) and finite_float(seg.value) for seg in segments)
        assert all(a.start < b.start for a, b in itertools.pairwise(segments))
    for t in (0.0, s.duration / 2, s.duration, *(seg.start for seg in s.roll), 1e300):
        sp = s.setpoint_at(t)
        assert all(math.isfinite(v) for v in (sp.z, sp.roll, sp.pitch, sp.yaw))
        in_force = [seg for seg in s.altitude if seg.start <= t][-1]
        assert sp.z == in_force.value
    # The one check that needs the vehicle: a numeric start speed must be within its limits.
    try:
        speed = s.initial_rotor_speed(VEHICLE)
    except ConfigError as exc:
        assert isinstance(s.rotor_speed, float)
        check_error(exc, path, "initial_state.rotor_speed")
    else:
        assert math.isfinite(speed) and VEHICLE.min_speed <= speed <= VEHICLE.max_speed
    assert s.source == str(path)


@dataclass(frozen=True)
class Kind:
    """One kind of file: its reference document, its loader and where it takes what."""

    name: str
    reference: Path
    loader: Callable[[Path], Any]
    record: type
    check: Callable[[Any, Path], None]
    nullable: Callable[[Loc], bool]  # a null here is allowed (no limit)
    negative_refused: Callable[[Loc], bool]  # a number < 0 here is refused
    zero_refused: Callable[[Loc], bool]  # a 0 here is refused
    related: Callable[[Loc], tuple[str, ...]]  # other keys a range check may name for a change here
    optional: frozenset[tuple[Loc, str]] = frozenset()  # (mapping, key): keys the file may have, absent here

    @cached_property
    def reference_doc(self) -> Any:
        return yaml.safe_load(self.reference.read_text(encoding="utf-8"))

    @property
    def raw(self) -> Any:
        """A fresh copy of the reference document, to be mutated."""
        return copy.deepcopy(self.reference_doc)

    def locations(self, predicate: Callable[[Loc, Any], bool]) -> list[Loc]:
        return [loc for loc, node in walk(self.reference_doc) if predicate(loc, node)]

    @cached_property
    def quantities(self) -> list[Loc]:
        return self.locations(lambda loc, node: is_quantity(node))

    @cached_property
    def mappings(self) -> list[Loc]:
        return self.locations(lambda loc, node: isinstance(node, dict))

    @cached_property
    def keys(self) -> list[Loc]:
        return self.locations(lambda loc, node: bool(loc) and isinstance(get(self.reference_doc, loc[:-1]), dict))

    @cached_property
    def numbers(self) -> list[Loc]:
        return self.locations(
            lambda loc, node: (
                isinstance(node, (int, float))
                and not isinstance(node, bool)
                and any(loc[: len(q) + 1] == (*q, "value") for q in self.quantities)
            )
        )

    def reported(self, loc: Loc) -> str:
        """Where an error at ``loc`` is reported: the quantity it is part of, else the location itself."""
        quantities = self.quantities
        for n in range(len(loc), 0, -1):
            if loc[:n] in quantities:
                return dotted(loc[:n])
        return dotted(loc)

    def load(self, doc: Any) -> tuple[Path, Any]:
        path = WORKDIR / f"{self.name}.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False, allow_unicode=True), encoding="utf-8")
        try:
            return path, self.loader(path)
        except ConfigError as exc:
            return path, exc


def _is_gain(loc: Loc) -> bool:
    return len(loc) >= 2 and loc[1] in ("kp", "ki", "kd")


def _is_time(loc: Loc) -> bool:
    return loc[:1] == ("duration",) or "from" in loc


GAINS = Kind(
    name="gains",
    reference=default_gains_path(),
    loader=load_gains,
    record=ControllerGains,
    check=check_gains,
    nullable=lambda loc: len(loc) == 2 and loc[1] in ("integral_limit", "output_limit"),
    negative_refused=lambda loc: True,  # gains >= 0, limits, angles and tau > 0
    zero_refused=lambda loc: not _is_gain(loc),
    related=lambda loc: (),
)
SCENARIO = Kind(
    name="scenario",
    reference=scenario_path("paper"),
    loader=load_scenario,
    record=Scenario,
    check=check_scenario,
    nullable=lambda loc: False,
    # Times, and the initial height above the ground; setpoint values may be anything.
    negative_refused=lambda loc: _is_time(loc) or (loc[:2] == ("initial_state", "position") and loc[-1] == 2),
    # The duration, and every segment start but the first (which must be 0).
    zero_refused=lambda loc: loc[:1] == ("duration",) or ("from" in loc and loc[2] != 0),
    # A segment's start is compared with the next one's too.
    related=lambda loc: (f"{dotted(loc[:2])}[{loc[2] + 1}].from",) if "from" in loc else (),
    optional=frozenset({((), "end_on")}),  # the paper's test has the default end_on
)
KINDS = [pytest.param(GAINS, id="gains"), pytest.param(SCENARIO, id="scenario")]


# --- values to put into a file ---------------------------------------------------------------------

VALUES = values(ALL_UNITS, ["hover", "idle", "paper", "1.0", "deg", "s", ""], ["value", "from", "kp"])
SCALAR, KEY, ANY_VALUE = VALUES.scalar, VALUES.key, VALUES.any_value
UNIT, QUANTITY_NODE = VALUES.unit, VALUES.quantity_node
UNKNOWN_UNIT, NOT_A_NUMBER = VALUES.unknown_unit, VALUES.not_a_number


def mutation(doc: Any) -> st.SearchStrategy[tuple[Any, tuple[str, ...] | None]]:
    """Change ``doc`` in place once; give the names an error may then report (None: any)."""
    return configmutations.mutation(doc, VALUES)


# --- the properties --------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_the_reference_file_loads_and_is_valid(kind: Kind) -> None:
    path, result = kind.load(kind.raw)
    assert isinstance(result, kind.record)
    kind.check(result, path)
    assert result == kind.loader(kind.reference)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(doc=ANY_VALUE)
def test_any_document_is_a_config_error_naming_the_file(kind: Kind, doc: Any) -> None:
    path, result = kind.load(doc)
    assert isinstance(result, ConfigError)  # nothing random is a whole file
    check_error(result, path)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data())
def test_any_mutation_loads_a_valid_record_or_names_the_file_and_key(kind: Kind, data: st.DataObject) -> None:
    doc = kind.raw
    names: list[str] = []
    anything = False
    for _ in range(data.draw(st.integers(1, 3))):
        doc, named = data.draw(mutation(doc))
        if named is None:
            anything = True
        else:
            names.extend(named)
    path, result = kind.load(doc)
    if isinstance(result, ConfigError):
        event("refused")
        check_error(result, path, *([] if anything else names))
    else:
        event("loaded")
        assert isinstance(result, kind.record)
        kind.check(result, path)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data())
def test_dropping_any_key_is_a_config_error_naming_it(kind: Kind, data: st.DataObject) -> None:
    loc = data.draw(st.sampled_from(kind.keys))
    doc = kind.raw
    del get(doc, loc[:-1])[loc[-1]]
    path, result = kind.load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, dotted(loc) if len(loc) == 1 else dotted(loc[:-1]))
    assert mentions(str(result), path, str(loc[-1]))


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data(), key=KEY, value=ANY_VALUE)
def test_an_unknown_key_anywhere_is_a_config_error_naming_it(
    kind: Kind, data: st.DataObject, key: Any, value: Any
) -> None:
    where = data.draw(st.sampled_from(kind.mappings))
    doc = kind.raw
    assume(key not in get(doc, where) and (where, key) not in kind.optional)
    get(doc, where)[key] = value
    path, result = kind.load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, dotted(where) if where else repr(str(key)))
    if not is_quantity(get(kind.raw, where)):  # _keys() names the key; a quantity shows itself
        assert repr(str(key)) in str(result)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data(), value=NON_FINITE)
def test_nan_inf_and_out_of_range_numbers_are_never_accepted(kind: Kind, data: st.DataObject, value: Any) -> None:
    loc = data.draw(st.sampled_from(kind.numbers))
    doc = kind.raw
    put(doc, loc, value)
    path, result = kind.load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, kind.reported(loc))
    assert "expected a finite number" in str(result)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data(), unit=st.one_of(UNKNOWN_UNIT, st.none(), st.integers(), st.lists(SCALAR, max_size=3)))
def test_an_unknown_unit_is_a_config_error_naming_the_key_and_the_unit(
    kind: Kind, data: st.DataObject, unit: Any
) -> None:
    loc = data.draw(st.sampled_from(kind.quantities))
    doc = kind.raw
    get(doc, loc)["unit"] = unit
    path, result = kind.load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, dotted(loc))
    assert f"unit {unit!r}" in str(result)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data(), value=NOT_A_NUMBER)
def test_a_value_that_is_not_a_number_is_a_config_error_naming_the_key(
    kind: Kind, data: st.DataObject, value: Any
) -> None:
    loc = data.draw(st.sampled_from(kind.numbers))
    doc = kind.raw
    put(doc, loc, value)
    path, result = kind.load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, kind.reported(loc))
    assert re.search(r"expected a (finite )?number, got " + re.escape(excerpt(value)), str(result))


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data(), value=st.one_of(SCALAR, st.lists(SCALAR, max_size=3)))
def test_a_quantity_that_is_not_a_value_unit_mapping_is_a_config_error(
    kind: Kind, data: st.DataObject, value: Any
) -> None:
    loc = data.draw(st.sampled_from(kind.quantities))
    doc = kind.raw
    put(doc, loc, value)
    path, result = kind.load(doc)
    if value is None and kind.nullable(loc):
        assert isinstance(result, kind.record), result  # null: no limit
        kind.check(result, path)
        assert getattr(getattr(result, loc[0]), loc[1]) is None
        return
    assert isinstance(result, ConfigError)
    check_error(result, path, dotted(loc))
    assert "expected" in str(result)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data(), value=st.one_of(st.sampled_from([-1, -1e-300, -1e300]), st.floats(max_value=-1e-9)))
def test_negative_numbers_are_refused_where_they_make_no_sense(kind: Kind, data: st.DataObject, value: float) -> None:
    loc = data.draw(st.sampled_from(kind.numbers))
    doc = kind.raw
    put(doc, loc, value)
    path, result = kind.load(doc)
    if kind.negative_refused(loc):
        assert isinstance(result, ConfigError)
    if isinstance(result, ConfigError):
        check_error(result, path, kind.reported(loc), *kind.related(loc))
    else:
        event("negative allowed here")
        kind.check(result, path)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(data=st.data(), value=st.sampled_from([0, 0.0, -0.0]))
def test_zero_is_refused_where_it_makes_no_sense(kind: Kind, data: st.DataObject, value: float) -> None:
    loc = data.draw(st.sampled_from(kind.numbers))
    doc = kind.raw
    put(doc, loc, value)
    path, result = kind.load(doc)
    if kind.zero_refused(loc):
        assert isinstance(result, ConfigError)
    if isinstance(result, ConfigError):
        check_error(result, path, kind.reported(loc), *kind.related(loc))
    else:
        event("zero allowed here")
        kind.check(result, path)


@pytest.mark.parametrize("kind", KINDS)
@FAST
@given(
    data=st.data(),
    value=st.one_of(
        st.floats(min_value=5e-324, max_value=1e-290),
        st.floats(min_value=1e290, max_value=1.7976931348623157e308),
        st.floats(min_value=-1.7976931348623157e308, max_value=-1e290),
    ),
)
def test_extreme_magnitudes_load_a_finite_record_or_are_refused(kind: Kind, data: st.DataObject, value: float) -> None:
    loc = data.draw(st.sampled_from(kind.numbers))
    doc = kind.raw
    put(doc, loc, value)
    path, result = kind.load(doc)
    if isinstance(result, ConfigError):
        event("refused")
        check_error(result, path, kind.reported(loc), *kind.related(loc))
    else:
        event("loaded")
        assert isinstance(result, kind.record)
        kind.check(result, path)


@FAST
@given(t=st.floats(allow_nan=True, allow_infinity=True) | st.integers(-5, 10) | st.booleans() | st.none())
def test_setpoint_at_any_time_is_the_segment_in_force_or_a_controller_error(t: Any) -> None:
    s = load_scenario(scenario_path("paper"))
    try:
        sp = s.setpoint_at(t)
    except ControllerError as exc:
        assert isinstance(t, bool) or not isinstance(t, (int, float)) or not (math.isfinite(t) and t >= 0)
        assert "scenario time must be a finite number >= 0 s" in str(exc)
        return
    assert not isinstance(t, bool) and math.isfinite(t) and t >= 0
    for channel in CHANNELS:
        in_force = [seg for seg in getattr(s, channel) if seg.start <= t][-1]
        assert getattr(sp, "z" if channel == "altitude" else channel) == in_force.value
