from __future__ import annotations

import numpy as np
import pytest

from quad_msgs_bridge.rotations import euler_to_quaternion
from quad_tools.view.scene import Decimator, Series, Trail, finite_rows, paths_of, setpoint_columns, vehicle_name


def test_a_lone_vehicle_is_quad_and_several_are_their_namespaces() -> None:
    assert vehicle_name("") == "quad"
    assert vehicle_name("/quad1") == "quad1"
    p = paths_of("quad0")
    assert (p.body, p.model, p.trail) == ("world/quad0", "world/quad0/model", "world/trails/quad0")
    assert (p.image, p.depth, p.plot("roll")) == ("camera/quad0/image", "camera/quad0/depth", "plots/quad0/roll")


def test_the_decimator_passes_one_stamp_per_period_of_sim_time() -> None:
    due = Decimator(0.04)
    passed = [k * 2_000_000 for k in range(101) if due.due(k * 2_000_000)]
    assert passed == [k * 40_000_000 for k in range(6)]


def test_a_series_keeps_the_first_of_each_stamp_and_empties_when_taken() -> None:
    s = Series(2)
    assert s.add(0, (1.0, 2.0))
    assert not s.add(0, (9.0, 9.0))  # a lockstep re-send
    assert not s.add(-1, (9.0, 9.0))
    assert s.add(2_000_000, (3.0, 4.0))
    t, values = s.take()
    assert t.tolist() == [0.0, 0.002]
    assert values.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    assert len(s) == 0
    t, values = s.take()
    assert values.shape == (0, 2)


def test_setpoint_columns_read_the_altitude_from_z_and_the_attitude_in_degrees() -> None:
    q = euler_to_quaternion(np.radians(10.0), np.radians(-5.0), np.radians(30.0))
    cols = setpoint_columns(np.array([1.0]), np.array([[1.5, *q]]))
    assert cols.altitude.tolist() == [1.5]
    assert cols.attitude[0] == pytest.approx([10.0, -5.0, 30.0])


def test_the_trail_keeps_its_last_points() -> None:
    trail = Trail(limit=3)
    trail.extend(np.arange(15.0).reshape(5, 3))
    assert trail.points == [(6.0, 7.0, 8.0), (9.0, 10.0, 11.0), (12.0, 13.0, 14.0)]


def test_rows_with_a_nan_are_not_drawn() -> None:
    assert finite_rows(np.array([[0.0, 1.0], [np.nan, 1.0]])).tolist() == [True, False]
