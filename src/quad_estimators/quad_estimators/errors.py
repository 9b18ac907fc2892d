"""Errors raised by the estimators' cores.

Configuration problems (a world without tags, a bad parameter) raise
``quad_msgs_bridge.errors.ConfigError`` so that every package reports them the same way;
``EstimatorError`` is for bad run-time inputs (an image of the wrong shape, an uncalibrated K).
"""


class EstimatorError(Exception):
    """A run-time input to an estimator is invalid; the message names it and what was expected."""
