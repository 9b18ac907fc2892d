import math

import pytest

from quad_controller.errors import ControllerError
from quad_controller.pid import PID


def make(**kw: float | None) -> PID:
    args: dict = {"kp": 0.0, "ki": 0.0, "kd": 0.0, "integral_limit": None, "output_limit": None}
    args.update(kw)
    return PID(**args)


def test_proportional() -> None:
    assert make(kp=2.0).update(1.5, 0.01) == pytest.approx(3.0)


def test_integral() -> None:
    pid = make(ki=0.5)
    for _ in range(10):
        u = pid.update(2.0, 0.1)
    assert pid.integral == pytest.approx(2.0)
    assert u == pytest.approx(1.0)
    assert pid.i_term == pytest.approx(1.0)


def test_derivative_finite_difference_no_first_kick() -> None:
    pid = make(kd=2.0)
    assert pid.update(1.0, 0.1) == 0.0  # no previous error: no kick
    assert pid.update(1.5, 0.1) == pytest.approx(2.0 * 5.0)
    assert pid.update(1.5, 0.0) == pytest.approx(2.0 * 5.0)  # dt == 0 holds the last rate


def test_derivative_on_measurement() -> None:
    pid = make(kp=1.0, kd=3.0)
    # A setpoint step changes the error but not the measured rate: no derivative kick.
    pid.update(0.0, 0.01, derivative=-0.0)
    u = pid.update(1.0, 0.01, derivative=-0.5)  # measured rate +0.5
    assert u == pytest.approx(1.0 - 1.5)
    assert pid.d_term == pytest.approx(-1.5)


def test_output_limit() -> None:
    pid = make(kp=10.0, output_limit=2.0)
    assert pid.update(1.0, 0.01) == 2.0
    assert pid.update(-1.0, 0.01) == -2.0


def test_integral_clamped() -> None:
    pid = make(ki=1.0, integral_limit=0.3)
    for _ in range(100):
        pid.update(1.0, 0.1)
    assert pid.integral == pytest.approx(0.3)


def test_conditional_integration_under_saturation_and_fast_recovery() -> None:
    pid = make(kp=1.0, ki=1.0, output_limit=1.0)
    for _ in range(1000):  # 10 s of a large error: the output saturates at once
        assert pid.update(5.0, 0.01) == 1.0
    assert pid.integral == 0.0  # never advanced while saturated in the error's direction
    # Error reverses: the output follows at once, no wound-up integral to unwind.
    assert pid.update(-0.5, 0.01) == pytest.approx(-0.5 - 0.005)


def test_integrates_when_saturated_against_the_error() -> None:
    pid = make(kp=1.0, ki=1.0, kd=10.0, output_limit=1.0)
    pid.update(0.1, 0.01, derivative=-1.0)  # output -9.9 -> -1, error +0.1: integrate
    assert pid.integral == pytest.approx(0.001)


def test_reset() -> None:
    pid = make(kp=1.0, ki=1.0, kd=1.0)
    pid.update(1.0, 0.1)
    pid.update(2.0, 0.1)
    pid.reset()
    assert pid.integral == 0.0
    assert pid.update(3.0, 0.1) == pytest.approx(3.0 + 0.3)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"kp": -1.0}, "kp must be >= 0"),
        ({"ki": math.nan}, "ki must be a finite number"),
        ({"kd": "1"}, "kd must be a finite number"),
        ({"integral_limit": 0.0}, "integral_limit must be > 0"),
        ({"output_limit": -2.0}, "output_limit must be > 0"),
    ],
)
def test_bad_construction(kw: dict, message: str) -> None:
    with pytest.raises(ControllerError, match=message):
        make(**kw)


def test_bad_update() -> None:
    pid = make(kp=1.0)
    with pytest.raises(ControllerError, match="PID dt must be a finite number >= 0"):
        pid.update(1.0, -0.1)
    with pytest.raises(ControllerError, match="PID error must be a finite number"):
        pid.update(math.nan, 0.1)
    with pytest.raises(ControllerError, match="PID derivative must be finite"):
        pid.update(1.0, 0.1, derivative=math.inf)
