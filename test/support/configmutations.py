"""Shared pieces of the config-file property tests: a YAML document as locations, values to put
into it, and one random mutation of it.

The vehicle file (test_vehicle_properties) and the controller's gains and scenario files
(test_config_properties) are checked the same way; only the units, the plausible words and
the keys that an error may name differ, and those are the arguments here.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, assume, settings
from hypothesis import strategies as st

from quad_msgs_bridge.errors import ConfigError

Loc = tuple[Any, ...]  # a path into the document: mapping keys and list indices


def fast(max_examples: int) -> settings:
    """Deterministic (same examples on every run) and without a .hypothesis/ database in the tree."""
    return settings(
        max_examples=max_examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


# --- the document as locations ---------------------------------------------------------------------


def walk(node: Any, loc: Loc = ()) -> Iterator[tuple[Loc, Any]]:
    yield loc, node
    if isinstance(node, dict):
        for key, value in node.items():
            yield from walk(value, (*loc, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from walk(value, (*loc, i))


def get(doc: Any, loc: Loc) -> Any:
    for part in loc:
        doc = doc[part]
    return doc


def put(doc: Any, loc: Loc, value: Any) -> None:
    get(doc, loc[:-1])[loc[-1]] = value


def dotted(loc: Loc) -> str:
    """How the loaders spell a location: ``rotors[2].angle``, ``setpoints.roll[1].from``."""
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else ("." if text else "") + str(part)
    return text


def is_quantity(node: Any) -> bool:
    return isinstance(node, dict) and set(node) == {"value", "unit"}


def mentions(message: str, path: Path, name: str) -> bool:
    """``name`` appears in the message after the file, as a whole key (``mass``, not ``masses``)."""
    rest = message[len(f"{path}: ") :] if message.startswith(f"{path}: ") else message
    return re.search(rf"(?<![\w.]){re.escape(name)}(?!\w)", rest) is not None


def check_error(exc: ConfigError, path: Path, *names: str) -> None:
    """The message starts with the file and names (one of) the keys."""
    message = str(exc)
    assert message.startswith(f"{path}: "), message
    if names:
        assert any(mentions(message, path, name) for name in names), (names, message)


# --- values to put into a file ---------------------------------------------------------------------

# Text that PyYAML writes and reads back unchanged (it turns NEL, LS, PS and other controls into spaces).
TEXT_CHARS = st.characters(blacklist_categories=("Cs", "Cc", "Zl", "Zp"))


def text(min_size: int = 0, max_size: int = 8) -> st.SearchStrategy[str]:
    return st.text(TEXT_CHARS, min_size=min_size, max_size=max_size)


NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf, 10**400, -(10**400)])
NUMBER = st.one_of(
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 0.0, -0.0, -1.0, 5e-324, 1.7976931348623157e308, -1e308, 10**400]),
)


@dataclass(frozen=True)
class Values:
    """The strategies of one kind of file: its units, its plausible words and keys."""

    all_units: list[str]
    scalar: st.SearchStrategy[Any]
    key: st.SearchStrategy[Any]
    any_value: st.SearchStrategy[Any]
    unit: st.SearchStrategy[Any]
    quantity_node: st.SearchStrategy[Any]
    unknown_unit: st.SearchStrategy[str]
    not_a_number: st.SearchStrategy[Any]


def values(all_units: Sequence[str], words: Sequence[str], key_words: Sequence[str]) -> Values:
    """words: strings the file's own values use ("hover", "deg"); key_words: its own keys."""
    units = sorted(all_units)
    scalar = st.one_of(st.none(), st.booleans(), NUMBER, text(max_size=8), st.sampled_from(list(words)))
    key = st.one_of(text(min_size=1, max_size=8), st.integers(-5, 5), st.none(), st.sampled_from(list(key_words)))
    any_value = st.recursive(
        scalar, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(key, inner, max_size=4), max_leaves=8
    )
    unit = st.one_of(st.sampled_from(units), text(max_size=8), scalar, st.lists(text(max_size=3), max_size=2))
    return Values(
        all_units=units,
        scalar=scalar,
        key=key,
        any_value=any_value,
        unit=unit,
        quantity_node=st.fixed_dictionaries(
            {"value": st.one_of(NUMBER, st.lists(NUMBER, max_size=4), any_value), "unit": unit}
        ),
        unknown_unit=text(max_size=10).filter(lambda u: u not in units),
        not_a_number=st.one_of(
            st.none(), st.booleans(), text(max_size=8), st.dictionaries(key, scalar, max_size=3)
        ).filter(lambda v: not isinstance(v, (int, float)) or isinstance(v, bool)),
    )


@st.composite
def mutation(
    draw: st.DrawFn, doc: Any, values: Values, related: Mapping[str, tuple[str, ...]] | None = None
) -> tuple[Any, tuple[str, ...] | None]:
    """Change ``doc`` in place once; give the names an error may then report (None: any).

    related: for a top-level key, the other keys an error about it may name instead (the
    weight is checked against the thrust limits, for one).
    """
    # Scaling a number keeps the file loadable often enough that acceptance is exercised too.
    kind = draw(st.sampled_from(["drop", "add", "replace", "scale", "scale", "scale", "unit", "number"]))
    locations = [loc for loc, _ in walk(doc)]
    if kind == "drop":
        targets = [loc for loc in locations if loc and isinstance(get(doc, loc[:-1]), (dict, list))]
        if not targets:
            return doc, None
        loc = draw(st.sampled_from(targets))
        del get(doc, loc[:-1])[loc[-1]]
    elif kind == "add":
        mappings = [loc for loc in locations if isinstance(get(doc, loc), dict)]
        if not mappings:
            return doc, None
        loc = draw(st.sampled_from(mappings))
        key = draw(values.key)
        assume(key not in get(doc, loc))
        get(doc, loc)[key] = draw(values.any_value)
        if not loc:
            return doc, (repr(str(key)),)  # the loader names an unknown top-level key
    else:
        if kind == "scale":
            targets = [loc for loc in locations if isinstance(get(doc, loc), float)]
        elif kind == "unit":
            targets = [(*loc, "unit") for loc in locations if is_quantity(get(doc, loc))]
        else:
            targets = [loc for loc in locations if loc]
        if not targets:
            return doc, None
        loc = draw(st.sampled_from(targets))
        if kind == "scale":
            new = get(doc, loc) * draw(st.sampled_from([-1.0, 0.0, 0.5, 2.0, 10.0, 1e3, 1e-3, 1e300, 1e-300]))
        elif kind == "unit":
            new = draw(st.one_of(st.sampled_from(values.all_units), values.unit))
        elif kind == "number":
            new = draw(NUMBER)
        else:
            new = draw(st.one_of(values.any_value, values.quantity_node))
        put(doc, loc, new)
    if not loc:
        return doc, None
    top = str(loc[0])
    return doc, (top, *(related or {}).get(top, ()))
