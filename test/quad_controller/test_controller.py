import dataclasses
import math

import numpy as np
import pytest

from quad_controller.controller import AltitudeAttitudeController, ControllerInput, Setpoint
from quad_controller.errors import ControllerError
from quad_controller.gains import ControllerGains
from quad_msgs_bridge.vehicle import VehicleParams

DT = 0.002


def state(**kw: float) -> ControllerInput:
    values = {"roll": 0.0, "pitch": 0.0, "yaw": 0.0, "p": 0.0, "q": 0.0, "r": 0.0, "z": 1.0, "vz": 0.0}
    values.update(kw)
    return ControllerInput(**values)


def test_hover_when_at_setpoint(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    w = c.update(Setpoint(1.0, 0.0, 0.0, 0.0), state(), DT)
    np.testing.assert_allclose(w, params.hover_speed, rtol=1e-12)
    assert c.last_thrust == pytest.approx(params.weight)
    np.testing.assert_allclose(c.last_torque, 0.0)


def test_positive_roll_error_speeds_up_left_rotor(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    w = c.update(Setpoint(1.0, math.radians(5.0), 0.0, 0.0), state(), DT)
    assert w[1] > w[3]
    assert w[0] == pytest.approx(w[2])
    expected = params.inertia[0] * gains.roll.kp * math.radians(5.0)
    assert c.last_torque[0] == pytest.approx(expected)


def test_pitch_and_yaw_signs(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    w = c.update(Setpoint(1.0, 0.0, math.radians(5.0), 0.0), state(), DT)
    assert w[2] > w[0]  # nose down (+pitch about +y) needs the rear rotor faster
    c.reset()
    w = c.update(Setpoint(1.0, 0.0, 0.0, math.radians(10.0)), state(), DT)
    assert w[0] > w[1] and w[2] > w[3]  # +yaw: the clockwise rotors 0 and 2 faster


def test_yaw_error_wraps(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    c.update(Setpoint(1.0, 0.0, 0.0, math.radians(179.0)), state(yaw=math.radians(-179.0)), DT)
    assert c.last_torque[2] < 0.0  # -2 deg the short way round, not +358 deg
    assert c.last_angular_acceleration[2] == pytest.approx(gains.yaw.kp * math.radians(-2.0))


def test_altitude_error_speeds_up_all(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    w = c.update(Setpoint(1.2, 0.0, 0.0, 0.0), state(), DT)
    assert np.all(w > params.hover_speed)
    np.testing.assert_allclose(w, w[0])
    c.reset()
    assert np.all(c.update(Setpoint(0.8, 0.0, 0.0, 0.0), state(), DT) < params.hover_speed)


def test_derivative_on_measurement(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    c.update(Setpoint(1.0, 0.0, 0.0, 0.0), state(vz=0.5, p=1.0), DT)
    assert c.last_acceleration == pytest.approx(-gains.altitude.kd * 0.5)
    assert c.last_angular_acceleration[0] == pytest.approx(-gains.roll.kd * 1.0)


def test_tilt_compensation(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    roll, pitch = math.radians(10.0), math.radians(-5.0)
    c.update(Setpoint(1.0, roll, pitch, 0.0), state(roll=roll, pitch=pitch), DT)
    assert c.last_thrust == pytest.approx(params.weight / (math.cos(roll) * math.cos(pitch)))
    # Beyond max_tilt_compensation the cosine product is floored.
    c.reset()
    c.update(Setpoint(1.0, 0.0, 0.0, 0.0), state(roll=math.radians(85.0)), DT)
    assert c.last_thrust == pytest.approx(params.weight / math.cos(gains.max_tilt_compensation))


def test_tilt_setpoint_clamped(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    c.update(Setpoint(1.0, math.radians(80.0), 0.0, 0.0), state(), DT)
    assert c.last_angular_acceleration[0] == pytest.approx(gains.roll.kp * gains.max_tilt)


def test_saturated_output_stays_in_limits(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    w = c.update(Setpoint(50.0, 0.5, -0.5, 3.0), state(z=0.0), DT)
    assert np.all(w >= params.min_speed - 1e-9) and np.all(w <= params.max_speed + 1e-9)


def test_reset_clears_integrators(params: VehicleParams, gains: ControllerGains) -> None:
    g = dataclasses.replace(gains, altitude=dataclasses.replace(gains.altitude, output_limit=None))
    c = AltitudeAttitudeController(params, g)
    for _ in range(100):
        c.update(Setpoint(1.1, 0.0, 0.0, 0.0), state(), DT)
    assert c.altitude_pid.integral > 0.0
    c.reset()
    assert c.altitude_pid.integral == 0.0


def test_bad_inputs(params: VehicleParams, gains: ControllerGains) -> None:
    c = AltitudeAttitudeController(params, gains)
    with pytest.raises(ControllerError, match=r"ControllerInput\.z must be a finite number"):
        state(z=math.nan)
    with pytest.raises(ControllerError, match=r"Setpoint\.roll must be a finite number"):
        Setpoint(1.0, math.inf, 0.0, 0.0)
    with pytest.raises(ControllerError, match="dt must be a finite number >= 0"):
        c.update(Setpoint(1.0, 0.0, 0.0, 0.0), state(), -DT)
    with pytest.raises(ControllerError, match="takes a Setpoint and a ControllerInput"):
        c.update(state(), state(), DT)  # type: ignore[arg-type]
