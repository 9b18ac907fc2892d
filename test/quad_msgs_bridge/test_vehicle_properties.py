"""Property tests of the parameter-file readers (units.quantity, units.read_yaml, vehicle.load_vehicle).

Whatever a vehicle file holds, loading it either gives a finite, physically valid VehicleParams or raises
ConfigError whose message starts with the file and names the key; never another exception.
"""

from __future__ import annotations

import atexit
import copy
import math
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

import configmutations
import numpy as np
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
    values,
    walk,
)
from hypothesis import assume, event, given
from hypothesis import strategies as st

from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.units import DIMENSIONS, quantity, read_yaml
from quad_msgs_bridge.vehicle import VehicleParams, load_vehicle, vehicle_from_mapping

FAST = fast(120)

HUMMINGBIRD = Path(__file__).resolve().parents[2] / "config" / "vehicles" / "hummingbird.yaml"
RAW: dict[str, Any] = yaml.safe_load(HUMMINGBIRD.read_text(encoding="utf-8"))
WORKDIR = Path(tempfile.mkdtemp(prefix="vehicle-properties-"))
atexit.register(shutil.rmtree, WORKDIR, ignore_errors=True)

QUANTITIES = [loc for loc, node in walk(RAW) if is_quantity(node)]
MAPPINGS = [loc for loc, node in walk(RAW) if isinstance(node, dict)]
KEYS = [(loc, key) for loc in MAPPINGS for key in get(RAW, loc)]
NUMBERS = [
    loc for loc, node in walk(RAW) if isinstance(node, (int, float)) and not isinstance(node, bool) and "value" in loc
]
ALL_UNITS = sorted({unit for units in DIMENSIONS.values() for unit in units})


def reported(loc: Loc) -> str:
    """Where an error at ``loc`` is reported: the quantity it is part of, else the location itself."""
    for n in range(len(loc), 0, -1):
        if loc[:n] in QUANTITIES:
            return dotted(loc[:n])
    return dotted(loc)


def write(doc: Any, name: str = "vehicle.yaml") -> Path:
    path = WORKDIR / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False, allow_unicode=True), encoding="utf-8")
    return path


def load(doc: Any) -> tuple[Path, VehicleParams | ConfigError]:
    path = write(doc)
    try:
        return path, load_vehicle(path)
    except ConfigError as exc:
        return path, exc


def check_valid(p: VehicleParams, path: Path) -> None:
    """What every loaded vehicle must satisfy: SI floats, finite, positive, physically consistent."""
    scalars = {
        "mass": p.mass,
        "arm_length": p.arm_length,
        "thrust_coefficient": p.thrust_coefficient,
        "torque_coefficient": p.torque_coefficient,
        "min_thrust": p.min_thrust,
        "max_thrust": p.max_thrust,
        "motor_time_constant_up": p.motor_time_constant_up,
        "motor_time_constant_down": p.motor_time_constant_down,
        "gravity": p.gravity,
        "rotor_radius": p.rotor_radius,
        **{f"inertia[{i}]": v for i, v in enumerate(p.inertia)},
        **{f"body_size[{i}]": v for i, v in enumerate(p.body_size)},
    }
    for key, value in scalars.items():
        assert isinstance(value, float), (key, value)
        assert math.isfinite(value) and value > 0.0, (key, value)
    # Derived: finite, but a subnormal gravity or a huge cT may round them down to 0.
    derived = {"weight": p.weight, "min_speed": p.min_speed, "hover_speed": p.hover_speed, "max_speed": p.max_speed}
    for key, value in derived.items():
        assert isinstance(value, float), (key, value)
        assert math.isfinite(value) and value >= 0.0, (key, value)
    assert p.min_speed <= p.max_speed
    assert len(p.inertia) == 3 and len(p.body_size) == 3
    ixx, iyy, izz = p.inertia
    assert ixx + iyy >= izz and iyy + izz >= ixx and izz + ixx >= iyy
    assert p.max_thrust > p.min_thrust
    assert p.max_thrust * len(p.rotors) > p.weight
    assert p.hover_speed <= p.max_speed
    assert len(p.rotors) >= 3
    assert len(set(p.rotor_names)) == len(p.rotors)
    assert all(isinstance(name, str) for name in p.rotor_names)
    positions = p.rotor_positions
    assert positions.shape == (len(p.rotors), 3) and np.isfinite(positions).all()
    assert all(math.isclose(math.hypot(*xyz), p.arm_length, rel_tol=1e-9, abs_tol=1e-11) for xyz in p.rotor_positions)
    assert set(p.reaction_signs.tolist()) <= {-1.0, 1.0}
    assert isinstance(p.name, str)
    assert p.source == str(path)


# --- values to put into a file ---------------------------------------------------------------------

VALUES = values(ALL_UNITS, ["cw", "ccw", "hover", "idle", "1.0", "kg", "rotor_0", ""], ["value", "xx", "min"])
SCALAR, KEY, ANY_VALUE = VALUES.scalar, VALUES.key, VALUES.any_value
UNIT, QUANTITY_NODE = VALUES.unit, VALUES.quantity_node
UNKNOWN_UNIT, NOT_A_NUMBER = VALUES.unknown_unit, VALUES.not_a_number

# Keys and values that a mutation names (for the error message) and how it changes the document.
RELATED = {
    # The weight is checked against the thrust limits, and so is their number of rotors.
    "mass": ("thrust_limits.max",),
    "gravity": ("thrust_limits.max",),
    "rotors": ("thrust_limits.max",),
}


def mutation(doc: Any) -> st.SearchStrategy[tuple[Any, tuple[str, ...] | None]]:
    """Change ``doc`` in place once; give the names an error may then report (None: any)."""
    return configmutations.mutation(doc, VALUES, RELATED)


# --- quantity --------------------------------------------------------------------------------------


@FAST
@given(node=st.one_of(QUANTITY_NODE, ANY_VALUE), dimension=st.sampled_from(sorted(DIMENSIONS)))
def test_quantity_gives_finite_si_floats_or_a_config_error_naming_where(node: Any, dimension: str) -> None:
    where = "f.yaml: some.key"
    try:
        result = quantity(node, dimension, where=where)
    except ConfigError as exc:
        event("refused")
        assert str(exc).startswith(f"{where}: ")
        return
    event("accepted")
    assert is_quantity(node) and node["unit"] in DIMENSIONS[dimension]
    factor = DIMENSIONS[dimension][node["unit"]]
    values = node["value"] if isinstance(node["value"], list) else [node["value"]]
    si = result if isinstance(result, list) else [result]
    assert isinstance(result, list) == isinstance(node["value"], list)
    assert len(si) == len(values)
    for given_value, value in zip(values, si, strict=True):
        assert isinstance(value, float) and math.isfinite(value)
        assert not isinstance(given_value, bool) and isinstance(given_value, (int, float))
        assert value == float(given_value) * factor


@FAST
@given(
    dimension=st.sampled_from(sorted(DIMENSIONS)),
    data=st.data(),
    value=st.floats(min_value=1e300, max_value=1.7976931348623157e308),
    sign=st.sampled_from([1.0, -1.0]),
)
def test_quantity_never_returns_inf_after_the_unit_conversion(
    dimension: str, data: st.DataObject, value: float, sign: float
) -> None:
    unit = data.draw(st.sampled_from(sorted(DIMENSIONS[dimension])))
    factor = DIMENSIONS[dimension][unit]
    where = "f.yaml: k"
    try:
        result = quantity({"value": sign * value, "unit": unit}, dimension, where=where)
    except ConfigError as exc:
        event("refused")
        assert math.isinf(value * factor)  # refused only when the SI value is not a float any more
        assert str(exc).startswith(f"{where}: ")
        return
    event("accepted")
    assert isinstance(result, float) and math.isfinite(result)
    assert result == sign * value * factor


@FAST
@given(value=NON_FINITE, dimension=st.sampled_from(sorted(DIMENSIONS)), as_list=st.booleans())
def test_quantity_refuses_non_finite_and_out_of_range_numbers(value: Any, dimension: str, as_list: bool) -> None:
    unit = sorted(DIMENSIONS[dimension])[0]
    node = {"value": [1.0, value] if as_list else value, "unit": unit}
    with pytest.raises(ConfigError, match=r"^f\.yaml: k: expected a finite number, got "):
        quantity(node, dimension, where="f.yaml: k")


# --- read_yaml: any bytes --------------------------------------------------------------------------

YAML_FRAGMENTS = [
    *["a", "mass", "name", "value", "unit", "kg", "rotors", "xx"],
    *[":", ": ", "\n", "  ", "- ", "{", "}", "[", "]", ",", "'", '"', "#", "|", ">", "? ", "\t", "\\"],
    *["!!float ", "!!int ", "!!bool ", "!!timestamp ", "!!str ", "!!binary ", "!!set ", "!!omap ", "!!null "],
    *["!!python/tuple ", "!foo ", "&a ", "*a", "<<: ", "%YAML 1.1\n", "---\n", "...\n", "@", "`"],
    *["2020-13-45", "2001-12-14t21:59:43.10-05:00", "2002-12-14", "0x1F", "0o17", "0b101", "1_000", "1:20"],
    *[".nan", ".inf", "-.inf", "1e400", "1.0e+400", "~", "null", "yes", "no", "1" + "0" * 4400],
    *["\x00", "\x07", "\ufeff", "\u2028", "é"],
]
YAML_TEXT = st.lists(st.one_of(st.sampled_from(YAML_FRAGMENTS), st.text(max_size=3)), max_size=25).map("".join)


@FAST
@given(content=st.one_of(YAML_TEXT.map(lambda t: t.encode("utf-8")), st.binary(max_size=40)))
def test_any_bytes_are_read_or_refused_with_a_config_error_naming_the_file(content: bytes) -> None:
    path = WORKDIR / "any.yaml"
    path.write_bytes(content)
    try:
        data = read_yaml(path, "vehicle")
    except ConfigError as exc:
        event("refused by read_yaml")
        check_error(exc, path)
        return
    try:
        params = vehicle_from_mapping(data, source=str(path))
    except ConfigError as exc:
        event("refused by the vehicle loader")
        check_error(exc, path)
        return
    check_valid(params, path)


@pytest.mark.parametrize(
    "text",
    [
        "a: 2020-13-01",  # a date that does not exist
        "a: !!float abc",
        "a: !!int abc",
        "a: !!timestamp abc",
        "a: !!bool abc",
        "a: " + "9" * 5000,  # more digits than Python converts
        "[" * 1000 + "]" * 1000,  # nested deeper than PyYAML's recursion goes
        "? [1]\n: 2",  # an unhashable key
    ],
)
def test_yaml_that_pyyaml_cannot_construct_is_a_config_error(text: str) -> None:
    path = WORKDIR / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match="^" + re.escape(f"{path}: invalid YAML (")):
        read_yaml(path, "vehicle")
    with pytest.raises(ConfigError, match="^" + re.escape(f"{path}: invalid YAML (")):
        load_vehicle(path)


@FAST
@given(doc=ANY_VALUE)
def test_any_document_is_a_config_error_naming_the_file(doc: Any) -> None:
    path, result = load(doc)
    assert isinstance(result, ConfigError)  # nothing random is a whole vehicle
    check_error(result, path)


# --- load_vehicle: the Hummingbird file, mutated -----------------------------------------------------


def test_the_unmutated_file_loads_and_is_valid() -> None:
    path, result = load(copy.deepcopy(RAW))
    assert isinstance(result, VehicleParams)
    check_valid(result, path)
    assert result == load_vehicle(HUMMINGBIRD)


@FAST
@given(data=st.data())
def test_any_mutation_loads_a_valid_vehicle_or_names_the_file_and_key(data: st.DataObject) -> None:
    doc = copy.deepcopy(RAW)
    names: list[str] = []
    anything = False
    for _ in range(data.draw(st.integers(1, 3))):
        doc, named = data.draw(mutation(doc))
        if named is None:
            anything = True
        else:
            names.extend(named)
    path, result = load(doc)
    if isinstance(result, VehicleParams):
        event("loaded")
        check_valid(result, path)
    else:
        event("refused")
        check_error(result, path, *([] if anything else names))


@FAST
@given(where=st.sampled_from(KEYS))
def test_dropping_any_key_is_a_config_error_naming_it(where: tuple[Loc, Any]) -> None:
    parent, key = where
    doc = copy.deepcopy(RAW)
    del get(doc, parent)[key]
    path, result = load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, dotted((*parent, key)) if not parent else dotted(parent))
    assert mentions(str(result), path, str(key)) or mentions(str(result), path, repr(key))


@FAST
@given(where=st.sampled_from(MAPPINGS), key=KEY, value=ANY_VALUE)
def test_an_unknown_key_anywhere_is_a_config_error_naming_where(where: Loc, key: Any, value: Any) -> None:
    doc = copy.deepcopy(RAW)
    assume(key not in get(doc, where))
    get(doc, where)[key] = value
    path, result = load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, dotted(where) if where else repr(str(key)))


@FAST
@given(where=st.sampled_from(NUMBERS), value=NON_FINITE)
def test_nan_inf_and_out_of_range_numbers_are_never_accepted(where: Loc, value: Any) -> None:
    doc = copy.deepcopy(RAW)
    get(doc, where[:-1])[where[-1]] = value
    path, result = load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, reported(where))
    assert "expected a finite number" in str(result)


@FAST
@given(where=st.sampled_from(QUANTITIES), unit=st.one_of(UNKNOWN_UNIT, st.none(), st.integers(), st.lists(SCALAR)))
def test_an_unknown_unit_is_a_config_error_naming_the_key_and_the_unit(where: Loc, unit: Any) -> None:
    doc = copy.deepcopy(RAW)
    get(doc, where)["unit"] = unit
    path, result = load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, dotted(where))
    assert f"unit {unit!r} is not a" in str(result)


@FAST
@given(where=st.sampled_from(NUMBERS), value=NOT_A_NUMBER)
def test_a_value_that_is_not_a_number_is_a_config_error_naming_the_key(where: Loc, value: Any) -> None:
    doc = copy.deepcopy(RAW)
    get(doc, where[:-1])[where[-1]] = value
    path, result = load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, reported(where))
    assert f"expected a number, got {excerpt(value)}" in str(result)


@FAST
@given(where=st.sampled_from(QUANTITIES), value=st.one_of(SCALAR, st.lists(SCALAR, max_size=3)))
def test_a_quantity_that_is_not_a_value_unit_mapping_is_a_config_error(where: Loc, value: Any) -> None:
    doc = copy.deepcopy(RAW)
    get(doc, where[:-1])[where[-1]] = value
    path, result = load(doc)
    assert isinstance(result, ConfigError)
    check_error(result, path, dotted(where))
    assert "expected a mapping {value: ..., unit: ...}" in str(result)


@FAST
@given(
    where=st.sampled_from([loc for loc in NUMBERS if loc[0] != "rotors"]),  # rotor angles may be anything
    value=st.one_of(st.sampled_from([0, 0.0, -0.0, -1, -1e-300, -1e300]), st.floats(max_value=0.0)),
)
def test_zero_or_negative_physical_quantities_are_refused(where: Loc, value: float) -> None:
    doc = copy.deepcopy(RAW)
    get(doc, where[:-1])[where[-1]] = value
    path, result = load(doc)
    assert isinstance(result, ConfigError)
    top = where[0]
    check_error(result, path, reported(where), str(top), *RELATED.get(top, ()))


@FAST
@given(
    where=st.sampled_from(NUMBERS),
    value=st.one_of(
        st.floats(min_value=5e-324, max_value=1e-290),
        st.floats(min_value=1e290, max_value=1.7976931348623157e308),
        st.sampled_from([5e-324, 2.2250738585072014e-308, 1.7976931348623157e308]),
    ),
)
def test_extreme_magnitudes_load_a_finite_vehicle_or_are_refused(where: Loc, value: float) -> None:
    """Subnormal and near-overflow numbers: the record and its derived speeds stay finite, or a ConfigError."""
    doc = copy.deepcopy(RAW)
    get(doc, where[:-1])[where[-1]] = value
    path, result = load(doc)
    if isinstance(result, VehicleParams):
        event("loaded")
        check_valid(result, path)
    else:
        event("refused")
        top = where[0]
        check_error(result, path, reported(where), str(top), *RELATED.get(top, ()))
