import math

import numpy as np
import pytest

from quad_controller.errors import ControllerError
from quad_controller.mixer import Mixer
from quad_msgs_bridge.vehicle import VehicleParams


@pytest.fixture(scope="module")
def mixer(params: VehicleParams) -> Mixer:
    return Mixer(params)


W = 400.0


def lone(i: int) -> np.ndarray:
    w = np.zeros(4)
    w[i] = W
    return w


@pytest.mark.parametrize(
    ("rotor", "signs"),
    [
        (0, (0, -1, +1)),  # front: nose up is -tau_y; CW -> +tau_z
        (1, (+1, 0, -1)),  # left: +tau_x; CCW -> -tau_z
        (2, (0, +1, +1)),  # rear
        (3, (-1, 0, -1)),  # right
    ],
)
def test_lone_rotor_signs_and_magnitudes(mixer: Mixer, params: VehicleParams, rotor: int, signs: tuple) -> None:
    t = params.thrust_coefficient * W * W
    wrench = mixer.wrench(lone(rotor))
    assert wrench[0] == pytest.approx(t)
    lever = params.arm_length * t
    expected = [signs[0] * lever, signs[1] * lever, signs[2] * params.torque_coefficient * W * W]
    np.testing.assert_allclose(wrench[1:], expected, rtol=1e-12, atol=1e-15)


def test_hover(mixer: Mixer, params: VehicleParams) -> None:
    w = mixer.speeds(params.weight, np.zeros(3))
    np.testing.assert_allclose(w, 411.64, atol=0.01)
    np.testing.assert_allclose(w * 60 / (2 * math.pi), 3930.9, atol=0.1)


@pytest.mark.parametrize("torque", [[0.05, 0.0, 0.0], [0.0, -0.03, 0.0], [0.0, 0.0, 0.01], [0.02, 0.01, -0.005]])
def test_round_trip_unsaturated(mixer: Mixer, params: VehicleParams, torque: list) -> None:
    tau = np.array(torque)
    w = mixer.speeds(params.weight * 1.1, tau)
    assert np.all(w > mixer.min_speed) and np.all(w < mixer.max_speed)
    np.testing.assert_allclose(mixer.wrench(w), [params.weight * 1.1, *tau], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    ("thrust", "torque"),
    [(100.0, [0, 0, 0]), (-5.0, [0, 0, 0]), (4.7, [5.0, 0, 0]), (4.7, [0, -5.0, 3.0]), (0.3, [0.2, 0.2, 0.2])],
)
def test_saturation_keeps_limits(mixer: Mixer, thrust: float, torque: list) -> None:
    w = mixer.speeds(thrust, np.array(torque, dtype=float))
    assert np.all(w >= mixer.min_speed - 1e-9) and np.all(w <= mixer.max_speed + 1e-9)


def test_saturation_preserves_thrust_and_torque_direction(mixer: Mixer, params: VehicleParams) -> None:
    tau = np.array([1.0, 0.5, 0.0])  # far beyond what the rotors give
    wrench = mixer.wrench(mixer.speeds(params.weight, tau))
    assert wrench[0] == pytest.approx(params.weight, rel=1e-9)
    assert wrench[1] > 0 and wrench[2] > 0
    assert wrench[2] / wrench[1] == pytest.approx(0.5, rel=1e-9)  # roll/pitch direction kept


def test_yaw_gives_way_to_roll(mixer: Mixer, params: VehicleParams) -> None:
    # Roll alone fits with the rotors at their limits; the yaw request then gets nothing.
    roll = mixer.wrench(mixer.speeds(params.weight, np.array([0.4, 0.0, 0.0])))[1]
    wrench = mixer.wrench(mixer.speeds(params.weight, np.array([0.4, 0.0, 0.2])))
    assert wrench[1] == pytest.approx(roll)
    assert wrench[0] == pytest.approx(params.weight)


def test_bad_inputs(mixer: Mixer) -> None:
    with pytest.raises(ControllerError, match="thrust and torque must be finite"):
        mixer.speeds(math.nan, np.zeros(3))
    with pytest.raises(ControllerError, match="thrust and torque must be finite"):
        mixer.speeds(1.0, np.zeros(2))
    with pytest.raises(ControllerError, match="speeds must be 4 finite numbers"):
        mixer.wrench(np.zeros(3))
