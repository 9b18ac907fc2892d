"""Errors raised by the shared contract package."""


class BridgeError(Exception):
    """Base class of every error this package raises."""


class ConfigError(BridgeError):
    """A parameter or scenario file is missing, malformed or out of range.

    The message always names the file and, where there is one, the key.
    """


class MessageError(BridgeError):
    """A ROS message violates the topic contract (size, names, finite values)."""


EXCERPT_LIMIT = 80  # characters of bad input an error quotes: enough to recognise it, never a whole file


def excerpt(value: object, limit: int = EXCERPT_LIMIT) -> str:
    """``repr(value)``, cut to ``limit`` characters with how much was left out: what an error quotes of
    bad input (``--scenario /etc/passwd`` once printed the whole file as its "got ...")."""
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text) - limit} more characters)"


def one_line(text: object) -> str:
    """``text`` with every run of whitespace (newlines too) made one space: PyYAML's errors span lines."""
    return " ".join(str(text).split())
