"""The linear model of the position loop that docs/position-control.md quotes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quad_controller.gains import default_gains_path, load_gains
from quad_controller.position_gains import default_position_gains_path, load_position_gains
from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.vehicle import load_vehicle
from quad_tools.analysis.position_model import AxisModel


@pytest.fixture(scope="module")
def model() -> AxisModel:
    return AxisModel.of(
        load_position_gains(default_position_gains_path()),
        load_gains(default_gains_path()),
        load_vehicle(default_vehicle()),
    )


def test_the_bundled_gains_are_stable_and_well_damped(model: AxisModel) -> None:
    assert (model.kp, model.vel_kp, model.vel_ki) == (0.95, 1.8, 0.4)
    assert (model.attitude_kp, model.attitude_kd) == (25.0, 6.0)  # Table II's roll loop
    assert model.motor_lag == pytest.approx(0.01875)
    assert max(p.real for p in model.poles()) < 0.0
    assert model.least_damping() == pytest.approx(0.51, abs=0.01)
    assert model.bandwidth() == pytest.approx(2.36, abs=0.02)


def test_stiffer_outer_gains_ring_on_the_papers_attitude_loop(model: AxisModel) -> None:
    stiff = dataclasses.replace(model, kp=1.5, vel_kp=3.0, vel_ki=0.8)
    assert 0.0 < stiff.least_damping() < 0.1
    ringing = max(stiff.poles(), key=lambda p: p.real)
    assert abs(ringing.imag) == pytest.approx(3.57, abs=0.05)
    too_stiff = dataclasses.replace(model, kp=3.0, vel_kp=4.0)
    assert max(p.real for p in too_stiff.poles()) > 0.0  # unstable


def test_a_step_is_followed_in_the_end(model: AxisModel) -> None:
    assert model.response(1e-4) == pytest.approx(1.0, abs=1e-3)  # the loop has an integrator's type
    assert abs(dataclasses.replace(model, feedforward=0).response(model.bandwidth())) == pytest.approx(
        1.0 / math.sqrt(2.0), abs=0.01
    )


def test_each_feed_forward_term_shrinks_the_circles_error(model: AxisModel) -> None:
    errors = [dataclasses.replace(model, feedforward=n).circle_error(speed=1.0, radius=1.0) for n in (0, 1, 2, 4)]
    assert errors[0] > errors[2] > errors[3]  # acceleration, then jerk and snap through the lag's inverse
    assert errors[3] < 0.001  # under a millimetre at 1 m/s in the linear model
    # Without the rotors' lag the inverse is exact: no error left at all.
    exact = dataclasses.replace(model, motor_lag=1e-6)
    assert exact.circle_error(speed=1.0, radius=1.0) < 1e-6
    assert np.isfinite(model.circle_error(speed=2.0, radius=1.0))
