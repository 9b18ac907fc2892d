"""Errors raised by the shared contract package."""


class BridgeError(Exception):
    """Base class of every error this package raises."""


class ConfigError(BridgeError):
    """A parameter or scenario file is missing, malformed or out of range.

    The message always names the file and, where there is one, the key.
    """


class MessageError(BridgeError):
    """A ROS message violates the topic contract (size, names, finite values)."""
