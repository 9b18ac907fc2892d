"""CDR bytes of a ROS message, as DDS puts them on the wire: every padding byte zero.

rclpy's serialize_message leaves its alignment padding and a few bytes past the
end uninitialised (measured: the same message gave different bytes in two
processes), so two runs that publish the same numbers would write different
bags. The intra-process path serialises for a recorder in the process, so it
needs the bytes DDS would have delivered: this module writes them.

For each message class it generates, once, a Python function from the class's
own rosidl description (SLOT_TYPES): fixed runs of numbers become one
struct.pack, strings and sequences carry their XCDR1 length and alignment. It
is also four to six times faster than serialize_message for the contract's
messages. A type it cannot describe (wstrings, sequences of octets or chars)
falls back to serialize_message. test_cdr.py checks the bytes against rosbags'
independent serializer and decodes them with rclpy.
"""

from __future__ import annotations

import array
import importlib
import struct
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
from rclpy.serialization import serialize_message
from rosidl_parser import definition as idl

# XCDR1, little endian, no options: what Fast DDS writes before every payload.
ENCAPSULATION = b"\x00\x01\x00\x00"

# IDL basic type -> (struct code, size in bytes). Octet and char are single bytes in rclpy.
_NUMBERS: dict[str, tuple[str, int]] = {
    "boolean": ("?", 1),
    "octet": ("c", 1),
    "int8": ("b", 1),
    "uint8": ("B", 1),
    "int16": ("h", 2),
    "uint16": ("H", 2),
    "int32": ("i", 4),
    "uint32": ("I", 4),
    "int64": ("q", 8),
    "uint64": ("Q", 8),
    "float": ("f", 4),
    "double": ("d", 8),
}
# What numpy reads a run of them as (arrays and sequences of numbers).
_DTYPES: dict[str, str] = {
    "boolean": "?",
    "int8": "<i1",
    "uint8": "<u1",
    "int16": "<i2",
    "uint16": "<u2",
    "int32": "<i4",
    "uint32": "<u4",
    "int64": "<i8",
    "uint64": "<u8",
    "float": "<f4",
    "double": "<f8",
}

Encoder = Callable[[Any], bytes]

# array.array type codes of rclpy's sequences of numbers (the byte order is the machine's).
_ARRAY_CODES = {
    "int8": "b",
    "uint8": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "int64": "q",
    "uint64": "Q",
    "float": "f",
    "double": "d",
}
_LITTLE = sys.byteorder == "little"

# A string's CDR record (length with its NUL, the UTF-8 bytes, the NUL), for the short strings
# that come again and again (frame ids, joint names); bounded so that a stream of distinct ones
# cannot grow it without end.
_STRINGS: dict[str, bytes] = {}
_STRINGS_KEPT = 256


def _string_record(value: str) -> bytes:
    data = value.encode()
    record = struct.pack("<I", len(data) + 1) + data + b"\x00"
    if len(data) <= 64 and len(_STRINGS) < _STRINGS_KEPT:
        _STRINGS[value] = record
    return record


_encoders: dict[type, Encoder] = {}


class Unsupported(Exception):
    """A field type this module does not encode (the caller falls back to serialize_message)."""


def serialize(msg: Any) -> bytes:
    """The message's CDR bytes with zeroed padding (serialize_message for what we cannot encode)."""
    encode = _encoders.get(type(msg))
    if encode is None:
        encode = encoder_for(type(msg))
    return encode(msg)


_PAD = (b"", b"\x00\x00\x00", b"\x00\x00", b"\x00")


def as_delivered(data: bytes) -> bytes:
    """CDR bytes as a Fast DDS reader receives them: zero-padded to a whole number of 4 bytes.

    Measured: a robot_description String serialized to 2754 bytes arrived as 2756 (the
    encapsulation's options left 0), so an in-process recorder pads the same way to write the
    bag an outside recorder would.
    """
    tail = len(data) & 3
    return data + _PAD[tail] if tail else data


def wire_encoder_for(msg_type: type) -> Encoder:
    """encoder_for's bytes as_delivered: what the intra-process path hands to a raw subscription."""
    encode = encoder_for(msg_type)

    def wire(msg: Any) -> bytes:
        data = encode(msg)
        tail = len(data) & 3
        return data + _PAD[tail] if tail else data

    return wire


def encoder_for(msg_type: type) -> Encoder:
    """The encoder of one message class, generated on first use."""
    encode = _encoders.get(msg_type)
    if encode is None:
        try:
            encode = _Generator().top(msg_type)
        except Unsupported:
            encode = serialize_message
        _encoders[msg_type] = encode
    return encode


def _message_class(t: idl.NamespacedType) -> type:
    cls: type = getattr(importlib.import_module(".".join(t.namespaces)), t.name)
    return cls


def _fields(msg_type: type) -> list[tuple[str, Any]]:
    names = list(msg_type.get_fields_and_field_types())  # type: ignore[attr-defined]
    return list(zip(names, msg_type.SLOT_TYPES, strict=True))  # type: ignore[attr-defined]


class _Generator:
    """Writes the source of one encoder; tracks what it knows of the offset's alignment.

    The offset is that of the payload (after the encapsulation header). ``residue``
    is known modulo ``modulus``: exactly after fixed-size fields, not at all after a
    string or a sequence (modulus 1), so padding is a constant where it can be and
    computed from len(buf) where it cannot.
    """

    def __init__(self) -> None:
        self.namespace: dict[str, Any] = {
            "_Z": bytes(8),
            "_np": np,
            "_U32": struct.Struct("<I"),
            "_ndarray": np.ndarray,
            "_array": array.array,
            "_strings": _STRINGS,
            "_string": _string_record,
        }
        for name, dtype in _DTYPES.items():
            self.namespace[f"_DT_{name}"] = np.dtype(dtype)
        self.lines: list[str] = []
        self.indent = 1
        self.fmt: list[str] = []
        self.args: list[str] = []
        self.residue, self.modulus = 0, 8
        self.counter = 0

    # -- output ---------------------------------------------------------------------------

    def top(self, msg_type: type) -> Encoder:
        self.emit("buf = bytearray(_HEAD)")
        self.namespace["_HEAD"] = ENCAPSULATION
        self.message(msg_type, "m")
        self.flush()
        self.emit("return bytes(buf)")
        return self.compile(msg_type, "m")

    def nested(self, msg_type: type) -> str:
        """A function name that appends one msg_type to buf (for sequences of messages)."""
        key = f"_enc_{msg_type.__module__.replace('.', '_')}_{msg_type.__name__}"
        if key not in self.namespace:
            sub = _Generator()
            sub.residue, sub.modulus = 0, 1  # called at any offset
            sub.message(msg_type, "m")
            sub.flush()
            self.namespace[key] = sub.compile(msg_type, "m", appending=True)
        return key

    def compile(self, msg_type: type, arg: str, *, appending: bool = False) -> Any:
        params = f"{arg}, buf" if appending else arg
        source = f"def encode({params}):\n" + "\n".join(self.lines) + "\n"
        scope = dict(self.namespace)
        exec(compile(source, f"<cdr encoder of {msg_type.__module__}.{msg_type.__name__}>", "exec"), scope)
        fn = scope["encode"]
        fn.source = source  # for debugging: the generated code
        return fn

    def emit(self, line: str) -> None:
        self.lines.append("    " * self.indent + line)

    def var(self, expr: str) -> str:
        self.counter += 1
        name = f"_v{self.counter}"
        self.emit(f"{name} = {expr}")
        return name

    def flush(self) -> None:
        if not self.fmt:
            return
        name = f"_S{len(self.namespace)}"
        self.namespace[name] = struct.Struct("<" + "".join(self.fmt))
        self.emit(f"buf += {name}.pack({', '.join(self.args)})")
        self.fmt, self.args = [], []

    # -- alignment --------------------------------------------------------------------------

    def align(self, size: int) -> None:
        if size == 1:
            return
        if size <= self.modulus:
            pad = (-self.residue) % size
            if pad:
                self.fmt.append(f"{pad}x")
                self.residue = (self.residue + pad) % self.modulus
            return
        self.flush()
        self.emit(f"buf += _Z[:-(len(buf) - 4) % {size}]")
        self.residue, self.modulus = 0, size

    def advance(self, n: int) -> None:
        self.residue = (self.residue + n) % self.modulus

    def forget(self) -> None:
        self.flush()
        self.residue, self.modulus = 0, 1

    # -- fields -----------------------------------------------------------------------------

    def message(self, msg_type: type, expr: str) -> None:
        slots = set(getattr(msg_type, "__slots__", ()))
        for name, t in _fields(msg_type):
            # rosidl_generator_py keeps field x in slot _x behind a property that returns it: the slot,
            # read directly, saves a Python call per field (the property where a class differs).
            attribute = f"_{name}" if f"_{name}" in slots else name
            self.field(t, f"{expr}.{attribute}")

    def field(self, t: Any, expr: str) -> None:
        if isinstance(t, idl.BasicType):
            if t.typename not in _NUMBERS:
                raise Unsupported(t.typename)
            code, size = _NUMBERS[t.typename]
            self.align(size)
            self.fmt.append(code)
            self.args.append(expr)
            self.advance(size)
        elif isinstance(t, idl.AbstractWString):
            raise Unsupported("wstring")
        elif isinstance(t, idl.AbstractString):
            self.string(self.var(expr))
        elif isinstance(t, idl.NamespacedType):
            self.message(_message_class(t), self.var(expr))
        elif isinstance(t, idl.Array):
            self.array(t, self.var(expr))
        elif isinstance(t, idl.AbstractSequence):
            self.sequence(t, self.var(expr))
        else:
            raise Unsupported(type(t).__name__)

    def string(self, value: str) -> None:
        self.align(4)
        self.flush()
        # Length, bytes and NUL in one piece, kept per string: frame ids and rotor names repeat.
        self.emit(f"buf += _strings.get({value}) or _string({value})")
        self.forget()

    def array(self, t: idl.Array, value: str) -> None:
        item = t.value_type
        if isinstance(item, idl.BasicType) and item.typename in _DTYPES:
            size = _NUMBERS[item.typename][1]
            self.align(size)
            self.flush()
            dt = f"_DT_{item.typename}"
            # rclpy keeps fixed arrays of numbers as numpy arrays of their dtype: no conversion then.
            arr = self.var(
                f"{value} if type({value}) is _ndarray and {value}.dtype is {dt} else _np.asarray({value}, {dt})"
            )
            self.emit(f"if {arr}.shape != ({t.size},):")
            self.emit(f"    raise ValueError('expected {t.size} elements, got ' + str({arr}.shape))")
            self.emit(f"buf += {arr}.tobytes()")
            self.advance(size * t.size)
            return
        self.emit(f"if len({value}) != {t.size}:")
        self.emit(f"    raise ValueError('expected {t.size} elements, got ' + str(len({value})))")
        self.elements(item, value)

    def sequence(self, t: idl.AbstractSequence, value: str) -> None:
        self.align(4)
        self.fmt.append("I")
        self.args.append(f"len({value})")
        self.advance(4)
        item = t.value_type
        if isinstance(item, idl.BasicType) and item.typename in _DTYPES:
            size = _NUMBERS[item.typename][1]
            self.flush()
            self.emit(f"if {value}:")
            self.indent += 1
            if size > 1:
                self.emit(f"buf += _Z[:-(len(buf) - 4) % {size}]")
            code = _ARRAY_CODES.get(item.typename)
            if code is not None and _LITTLE:
                # rclpy keeps sequences of numbers as array.array: its bytes are the wire's.
                self.emit(
                    f"buf += {value}.tobytes() if type({value}) is _array and {value}.typecode == {code!r} else "
                    f"_np.asarray({value}, _DT_{item.typename}).tobytes()"
                )
            else:
                self.emit(f"buf += _np.asarray({value}, _DT_{item.typename}).tobytes()")
            self.indent -= 1
            self.forget()
            return
        self.elements(item, value)

    def elements(self, item: Any, value: str) -> None:
        """Each element of an array or sequence of strings or messages, at an offset known no longer."""
        self.forget()
        if isinstance(item, idl.AbstractWString) or not isinstance(item, idl.AbstractString | idl.NamespacedType):
            raise Unsupported(type(item).__name__)
        element = f"_e{self.counter}"
        self.counter += 1
        self.emit(f"for {element} in {value}:")
        self.indent += 1
        if isinstance(item, idl.NamespacedType):
            self.emit(f"{self.nested(_message_class(item))}({element}, buf)")
        else:
            self.emit("buf += _Z[:-(len(buf) - 4) % 4]")
            self.emit(f"buf += _strings.get({element}) or _string({element})")
        self.indent -= 1


_TIME = struct.Struct("<iI")


def clock_ns(data: bytes | memoryview) -> int:
    """The time of a serialized rosgraph_msgs/Clock (or builtin_interfaces/Time), in ns.

    Little endian only, as every DDS this project meets writes it (ENCAPSULATION); a
    big-endian or truncated payload raises ValueError rather than reading a wrong time.
    """
    if len(data) < 12 or bytes(data[:2]) != ENCAPSULATION[:2]:
        raise ValueError(f"not a little-endian CDR Clock of 12 bytes or more: {bytes(data[:16])!r}")
    sec, nanosec = _TIME.unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec
