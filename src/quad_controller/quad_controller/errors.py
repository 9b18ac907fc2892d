"""Errors raised by the controller core.

Configuration problems (gains and scenario files) raise
``quad_msgs_bridge.errors.ConfigError`` so that every package reports bad files
the same way; ``ControllerError`` is for bad run-time inputs (NaN, negative dt).
"""


class ControllerError(Exception):
    """A run-time input to the filter, PID, mixer or controller is invalid."""
