"""Errors raised by the ROS-free simulator core."""


class SimError(Exception):
    """Base class of every error this package raises (bad commands, broken invariants)."""


class SimConfigError(SimError):
    """A simulator parameter is out of range; the message names the parameter and the allowed range."""
