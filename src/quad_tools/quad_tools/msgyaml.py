"""Message <-> plain data <-> YAML, as ``ros2 topic echo`` prints and ``ros2 topic pub`` reads.

rosidl_runtime_py is not among the wheels (docs/design.md pitfall 12), so this is our
own walk over a message class's ``get_fields_and_field_types()`` and
``SLOT_TYPES``. Pure: no rclpy node, no graph. Nothing here evaluates user text:
YAML goes through ``yaml.safe_load`` and every field is set by name after a type
check, so a bad value is one clear error naming the field and the type.
"""

from __future__ import annotations

import array
import importlib
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import yaml
from rosidl_parser.definition import (
    AbstractGenericString,
    AbstractNestedType,
    AbstractWString,
    Array,
    BasicType,
    BoundedSequence,
    BoundedString,
    BoundedWString,
    NamespacedType,
)

from .errors import CliError


class MessageValueError(CliError):
    """A value that does not fit the message (unknown field, wrong type, out of range, bad YAML)."""


# Integer ranges by IDL type name; the generated setters only assert them, and
# asserts vanish under python -O, so we check before we set.
_INT_RANGES: dict[str, tuple[int, int]] = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
    "octet": (0, 255),
    "byte": (0, 255),
    "char": (0, 255),
}
_FLOAT_MAX = {"float": 3.4028234663852886e38, "double": sys.float_info.max, "long double": sys.float_info.max}

NowFn = Callable[[], Any]  # returns a builtin_interfaces/msg/Time


# --- names ---------------------------------------------------------------------------------------


def message_name(msg_or_type: Any) -> str:
    """An instance or class -> ``pkg/msg/Name``."""
    cls = msg_or_type if isinstance(msg_or_type, type) else type(msg_or_type)
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def _namespaced_class(slot: NamespacedType) -> Any:
    module = importlib.import_module(".".join(slot.namespaces))
    return getattr(module, slot.name)


def _type_text(slot: Any) -> str:
    """The element type as ros2 names it in ``--no-arr`` placeholders."""
    if isinstance(slot, NamespacedType):
        return "/".join([*slot.namespaces, slot.name])
    if isinstance(slot, AbstractWString):
        return "wstring"
    if isinstance(slot, AbstractGenericString):
        return "string"
    if isinstance(slot, BasicType):
        return "uint8" if slot.typename == "char" else slot.typename
    return "unknown"


def _fields(msg_type: Any) -> list[tuple[str, Any]]:
    """(field name, SLOT_TYPE) in declaration order."""
    return list(zip(msg_type.get_fields_and_field_types().keys(), msg_type.SLOT_TYPES, strict=True))


def is_message(value: Any) -> bool:
    return hasattr(type(value), "get_fields_and_field_types") and hasattr(type(value), "SLOT_TYPES")


# --- message -> plain data -----------------------------------------------------------------------


def abbreviate(value: Any, slot: AbstractNestedType) -> str:
    """``'<sequence type: double, length: 4>'`` / ``'<array type: double[36]>'``, as ros2 --no-arr prints."""
    inner = _type_text(slot.value_type)
    if isinstance(slot, Array):
        return f"<array type: {inner}[{slot.size}]>"
    if isinstance(slot, BoundedSequence):
        return f"<sequence type: {inner}[{slot.maximum_size}], length: {len(value)}>"
    return f"<sequence type: {inner}, length: {len(value)}>"


TRUNCATED = "..."
"""What ends a truncated sequence (as its last element) or a truncated string, as in ros2."""


def _cut(value: Any, truncate_length: int | None) -> tuple[Any, bool]:
    """(the first ``truncate_length`` items of ``value``, whether any were cut); a slice, not a copy of all."""
    if truncate_length is None:
        return value, False
    if truncate_length < 0:
        raise ValueError(f"truncate_length must be >= 0 or None, got {truncate_length}")
    if len(value) > truncate_length:
        return value[:truncate_length], True
    return value, False


def _string(value: str, truncate_length: int | None) -> str:
    head, cut = _cut(value, truncate_length)
    return head + TRUNCATED if cut else head


def _scalar(value: Any, truncate_length: int | None = None) -> Any:
    """numpy scalars and 1-byte octets -> plain Python, so YAML prints them as numbers; long strings cut."""
    if isinstance(value, (bytes, bytearray)):
        return value[0] if len(value) == 1 else _sequence(value, None, False, truncate_length)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, str):
        return _string(value, truncate_length)
    return value


def _sequence(value: Any, inner: Any, no_arr: bool, truncate_length: int | None) -> list[Any]:
    """A sequence or array -> a list; cut first, so a 230400-byte image costs only its first items."""
    head, cut = _cut(value, truncate_length)
    items: list[Any]
    if isinstance(head, (bytes, bytearray)):
        items = list(head)
    elif isinstance(head, (array.array, np.ndarray)):
        items = head.tolist()  # numbers only: Python ints/floats/bools, as _scalar makes them one by one
    else:
        items = [_plain(v, inner, no_arr, truncate_length) for v in head]
    return [*items, TRUNCATED] if cut else items


def _plain(value: Any, slot: Any, no_arr: bool, truncate_length: int | None = None) -> Any:
    if isinstance(slot, AbstractNestedType):
        if no_arr:
            return abbreviate(value, slot)
        return _sequence(value, slot.value_type, no_arr, truncate_length)
    if isinstance(slot, NamespacedType):
        return to_dict(value, no_arr=no_arr, truncate_length=truncate_length)
    return _scalar(value, truncate_length)


def to_dict(msg: Any, *, no_arr: bool = False, truncate_length: int | None = None) -> dict[str, Any]:
    """A message -> a dict in field order (nested messages as dicts, arrays as lists).

    ``truncate_length`` N (None: everything) keeps the first N items of a longer sequence,
    array or bytes value followed by ``'...'``, and the first N characters of a longer string
    followed by ``...``, at every depth, as ros2's message_to_ordereddict does.
    """
    return {name: _plain(getattr(msg, name), slot, no_arr, truncate_length) for name, slot in _fields(type(msg))}


def dump_yaml(data: Any, *, flow_style: bool = False) -> str:
    """YAML text the way ros2 prints it: field order kept, block style, no line wrapping."""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=flow_style, allow_unicode=True, width=sys.maxsize)


def to_yaml(msg: Any, *, no_arr: bool = False, flow_style: bool = False, truncate_length: int | None = None) -> str:
    return dump_yaml(to_dict(msg, no_arr=no_arr, truncate_length=truncate_length), flow_style=flow_style)


def to_csv(value: Any, *, no_arr: bool = False, truncate_length: int | None = None) -> str:
    """One line of comma-separated leaf values in field order, as ``ros2 topic echo --csv``.

    A sequence longer than ``truncate_length`` N gives its first N values and then ``...``; a
    longer string its first N characters and ``...`` (as ros2's message_to_csv).
    """
    if is_message(value):
        parts = []
        for name, slot in _fields(type(value)):
            field = getattr(value, name)
            if isinstance(slot, AbstractNestedType) and no_arr:
                parts.append(abbreviate(field, slot))
            else:
                parts.append(to_csv(field, no_arr=no_arr, truncate_length=truncate_length))
        return ",".join(parts)
    if isinstance(value, (list, tuple, array.array, np.ndarray)) or (
        isinstance(value, (bytes, bytearray)) and len(value) != 1
    ):
        head, cut = _cut(value, truncate_length)
        if isinstance(head, (bytes, bytearray, array.array, np.ndarray)):
            items = [str(v) for v in (head if isinstance(head, (bytes, bytearray)) else head.tolist())]
        else:
            items = [to_csv(v, no_arr=no_arr, truncate_length=truncate_length) for v in head]
        return ",".join([*items, TRUNCATED] if cut else items)
    return str(_scalar(value, truncate_length))


def select_field(msg: Any, path: str) -> tuple[Any, Any]:
    """``--field a.b.c``: (value, SLOT_TYPE or None for the whole message); error names the bad part."""
    value: Any = msg
    slot: Any = None
    for part in [p for p in path.split(".") if p]:
        if not is_message(value):
            raise MessageValueError(f"invalid field {path!r}: {part!r} is below a non-message value")
        fields = dict(_fields(type(value)))
        if part not in fields:
            raise MessageValueError(
                f"invalid field {path!r}: {message_name(value)} has no field {part!r} (fields: {', '.join(fields)})"
            )
        value, slot = getattr(value, part), fields[part]
    return value, slot


def render_value(
    value: Any,
    slot: Any,
    *,
    no_arr: bool = False,
    csv: bool = False,
    flow_style: bool = False,
    truncate_length: int | None = None,
) -> str:
    """The text echo prints for one (sub-)message or field, without the trailing ``---``.

    ``truncate_length`` N (None: everything) cuts sequences, arrays, bytes and strings longer
    than N to N items plus ``...``; ``no_arr`` takes precedence (an array prints as its type).
    """
    if csv:
        if isinstance(slot, AbstractNestedType) and no_arr:
            return abbreviate(value, slot)
        return to_csv(value, no_arr=no_arr, truncate_length=truncate_length)
    if slot is None or isinstance(slot, NamespacedType):
        return to_yaml(value, no_arr=no_arr, flow_style=flow_style, truncate_length=truncate_length).rstrip("\n")
    plain = _plain(value, slot, no_arr, truncate_length)
    if isinstance(plain, list):
        return dump_yaml(plain, flow_style=flow_style).rstrip("\n")
    return str(plain)


# --- plain data / YAML -> message ----------------------------------------------------------------


def parse_values(text: str) -> dict[str, Any]:
    """The VALUES argument of ``pub``: a YAML mapping (empty means all defaults)."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        at = f" at line {where.line + 1} column {where.column + 1}" if where is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise MessageValueError(f"values {text!r} are not valid YAML: {problem}{at}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise MessageValueError(
            f"values {text!r} must be a YAML mapping like '{{field: value}}', got {type(data).__name__}"
        )
    return data


def from_yaml(msg_type: Any, text: str, *, now: NowFn | None = None) -> Any:
    return from_dict(msg_type, parse_values(text), now=now)


def from_dict(msg_type: Any, data: Any, *, now: NowFn | None = None, path: str = "") -> Any:
    """A new ``msg_type`` with ``data``'s fields set; fields not named keep their defaults."""
    msg = msg_type()
    _fill(msg, data, now, path)
    return msg


def _where(path: str) -> str:
    return path or "<message>"


def _fill(msg: Any, data: Any, now: NowFn | None, path: str) -> None:
    name = message_name(msg)
    if name == "builtin_interfaces/msg/Time" and data == "now":
        data = _now(now, path)
    elif name == "std_msgs/msg/Header" and data == "auto":
        data = {"stamp": _now(now, path)}
    if is_message(data) and type(data) is type(msg):
        data = to_dict(data)
    if not isinstance(data, dict):
        raise MessageValueError(f"{_where(path)}: expected a mapping for {name}, got {_kind(data)}")
    fields = dict(_fields(type(msg)))
    for key, value in data.items():
        if not isinstance(key, str) or key not in fields:
            raise MessageValueError(
                f"{_where(path)}: {name} has no field {key!r} (fields: {', '.join(fields) or 'none'})"
            )
        sub = f"{path}.{key}" if path else key
        converted = _convert(value, fields[key], now, sub, current=getattr(msg, key))
        try:
            setattr(msg, key, converted)
        except (AssertionError, TypeError, ValueError) as exc:  # the generated setter's own checks
            raise MessageValueError(f"{sub}: {exc}") from None


def _now(now: NowFn | None, path: str) -> Any:
    if now is None:
        raise MessageValueError(f"{_where(path)}: 'now'/'auto' needs a clock, none is available here")
    return to_dict(now())


def _kind(value: Any) -> str:
    return f"{type(value).__name__} {value!r}" if not isinstance(value, (dict, list)) else type(value).__name__


def _convert(value: Any, slot: Any, now: NowFn | None, path: str, *, current: Any = None) -> Any:
    if isinstance(slot, AbstractNestedType):
        return _convert_sequence(value, slot, now, path)
    if isinstance(slot, NamespacedType):
        cls = _namespaced_class(slot)
        msg = cls() if current is None else current
        _fill(msg, value, now, path)
        return msg
    if isinstance(slot, AbstractGenericString):
        if not isinstance(value, str):
            raise MessageValueError(f"{path}: expected a string, got {_kind(value)} (quote it in YAML)")
        if isinstance(slot, (BoundedString, BoundedWString)) and len(value) > slot.maximum_size:
            raise MessageValueError(f"{path}: string longer than its bound {slot.maximum_size}")
        return value
    if isinstance(slot, BasicType):
        return _convert_basic(value, slot.typename, path)
    raise MessageValueError(f"{path}: unsupported field type {slot!r}")


def _convert_basic(value: Any, typename: str, path: str) -> Any:
    if typename == "boolean":
        if not isinstance(value, bool):
            raise MessageValueError(f"{path}: expected a boolean (true/false), got {_kind(value)}")
        return value
    if typename in _FLOAT_MAX:
        if isinstance(value, str):
            # PyYAML reads 1e3 (no dot) as a string; float() of it is not evaluation.
            try:
                value = float(value)
            except ValueError:
                raise MessageValueError(f"{path}: expected a number ({typename}), got {_kind(value)}") from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MessageValueError(f"{path}: expected a number ({typename}), got {_kind(value)}")
        number = float(value) if not isinstance(value, int) or abs(value) < 2**1023 else math.inf
        if not math.isinf(number) and not math.isnan(number) and abs(number) > _FLOAT_MAX[typename]:
            raise MessageValueError(f"{path}: {value!r} is out of range for {typename}")
        return number
    if typename in _INT_RANGES:
        if typename == "char" and isinstance(value, str) and len(value) == 1:
            value = ord(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise MessageValueError(f"{path}: expected an integer ({typename}), got {_kind(value)}")
        low, high = _INT_RANGES[typename]
        if not low <= value <= high:
            raise MessageValueError(f"{path}: {value} is out of range for {typename} [{low}, {high}]")
        if typename in ("octet", "byte"):
            return bytes([value])  # rclpy keeps an octet as a 1-byte bytes object
        return value
    raise MessageValueError(f"{path}: unsupported basic type {typename}")


def _convert_sequence(value: Any, slot: AbstractNestedType, now: NowFn | None, path: str) -> Any:
    if isinstance(value, (str, bytes, dict)) or not isinstance(value, Sequence):
        raise MessageValueError(f"{path}: expected a list of {_type_text(slot.value_type)}, got {_kind(value)}")
    if isinstance(slot, Array) and len(value) != slot.size:
        raise MessageValueError(f"{path}: expected exactly {slot.size} values, got {len(value)}")
    if isinstance(slot, BoundedSequence) and len(value) > slot.maximum_size:
        raise MessageValueError(f"{path}: at most {slot.maximum_size} values allowed, got {len(value)}")
    # an octet sequence stays a list of 1-byte bytes objects, as rclpy makes its default
    return [_convert(v, slot.value_type, now, f"{path}[{i}]") for i, v in enumerate(value)]
