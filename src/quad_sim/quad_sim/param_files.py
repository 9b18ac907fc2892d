"""The one step the simulator's parameter files (sensors, aero) share: a section into its record."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, TypeVar

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.units import read_section

from .errors import SimConfigError

R = TypeVar("R")


def read_record(node: Any, table: Mapping[str, tuple[str, int]], record: type[R], *, section: str, source: str) -> R:
    """``section`` of the file ``source`` by its table of key -> (dimension, length), checked by ``record``.

    The record's own SimConfigError becomes a ConfigError naming the file and the key.
    """
    values = read_section(node, table, f"{source}: {section}")
    try:
        return record(**values)
    except SimConfigError as exc:
        raise ConfigError(f"{source}: {section}.{exc}") from None
