"""sim_node's parameters for readers outside the process: checked before anything starts."""

from __future__ import annotations

import pytest

from quad_sim.errors import SimConfigError
from quad_sim.node.sim_settings import MAX_READER_WINDOW, PARAMETERS, reader_window, window_for_camera


def test_defaults_are_valid() -> None:
    assert reader_window(PARAMETERS["reader_window"].default) == 250
    assert PARAMETERS["discovery_settle"].default == 3.0
    assert not PARAMETERS["reader_window"].live


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (-1, "whole number of steps >= 0"),
        (2.5, "whole number of steps >= 0"),
        (True, "whole number of steps >= 0"),
        ("250", "whole number of steps >= 0"),
        (MAX_READER_WINDOW + 1, "at most 500 steps"),
    ],
)
def test_a_bad_window_is_refused(value: object, match: str) -> None:
    with pytest.raises(SimConfigError, match=match):
        reader_window(value)


def test_a_camera_shrinks_the_window_to_half_its_history() -> None:
    # 100 frames of history: 50 frames between two waits at most.
    assert window_for_camera(250, sensor_rate=500.0, camera_rate=30.0, camera_depth=100) == 250
    assert window_for_camera(250, sensor_rate=500.0, camera_rate=500.0, camera_depth=100) == 50
    assert window_for_camera(250, sensor_rate=500.0, camera_rate=None, camera_depth=100) == 250
    assert window_for_camera(0, sensor_rate=500.0, camera_rate=500.0, camera_depth=100) == 0
    assert window_for_camera(250, sensor_rate=500.0, camera_rate=500.0, camera_depth=1) == 1
