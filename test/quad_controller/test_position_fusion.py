"""The position fusion: signs and units of the prediction, the pull of a measurement, and a late
measurement giving exactly what an on-time one gives."""

from __future__ import annotations

import numpy as np
import pytest

from quad_controller.errors import ControllerError
from quad_controller.position_fusion import PositionFusion

G = 9.81
STEP = 2_000_000  # ns
LEVEL = np.eye(3)
HOVER = np.array([0.0, 0.0, G])  # what a level accelerometer reads in a hover


def _fusion(**kw: object) -> PositionFusion:
    args: dict[str, object] = {
        "initial_position": np.array([1.0, 2.0, 3.0]),
        "initial_sigma": 0.1,
        "accel_noise": 0.5,
        "gravity": G,
    }
    args.update(kw)
    return PositionFusion(**args)  # type: ignore[arg-type]


def test_a_hover_reading_holds_the_position() -> None:
    f = _fusion()
    for k in range(500):
        state = f.predict(k * STEP, LEVEL, HOVER)
    assert state.position == pytest.approx([1.0, 2.0, 3.0], abs=1e-12)
    assert state.velocity == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)


def test_free_fall_reads_zero_and_falls_at_g() -> None:
    f = _fusion()
    for k in range(501):
        state = f.predict(k * STEP, LEVEL, np.zeros(3))
    assert state.velocity[2] == pytest.approx(-G * 1.0, rel=1e-9)
    assert state.position[2] == pytest.approx(3.0 - 0.5 * G * 1.0, rel=1e-9)


def test_the_attitude_turns_the_specific_force_into_the_world() -> None:
    # Rolled 90 deg about x: the body's z axis points along world -y, so thrust pushes towards -y.
    roll = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    f = _fusion()
    for k in range(251):
        state = f.predict(k * STEP, roll, np.array([0.0, 0.0, 2.0]))
    assert state.velocity == pytest.approx([0.0, -2.0 * 0.5, -G * 0.5], rel=1e-9)


def test_a_measurement_pulls_the_estimate_and_shrinks_its_covariance() -> None:
    f = _fusion()
    before = f.predict(0, LEVEL, HOVER)
    f.measure(0, np.array([1.1, 2.0, 3.0]), np.eye(3) * 0.1**2)
    after = f.state()
    assert after.position[0] == pytest.approx(1.05)  # equal variances: halfway
    assert after.covariance[0, 0] == pytest.approx(before.covariance[0, 0] / 2)


def test_a_late_measurement_gives_what_an_on_time_one_gives() -> None:
    rng = np.random.default_rng(5)
    forces = HOVER + rng.normal(0, 0.3, (200, 3))
    z = np.array([1.2, 1.9, 3.1])
    r = np.diag([0.01, 0.02, 0.03])
    on_time, late = _fusion(), _fusion()
    for k in range(200):
        on_time.predict(k * STEP, LEVEL, forces[k])
        if k == 50:
            on_time.measure(50 * STEP, z, r)
        if k == 120:
            on_time.measure(120 * STEP, z + 0.1, r)
    for k in range(200):
        late.predict(k * STEP, LEVEL, forces[k])
        if k == 130:  # both arrive late, the newer first
            late.measure(120 * STEP, z + 0.1, r)
            late.measure(50 * STEP, z, r)
    a, b = on_time.state(), late.state()
    assert np.array_equal(a.position, b.position) or np.allclose(a.position, b.position, atol=1e-12)
    assert np.allclose(a.covariance, b.covariance, atol=1e-15)
    assert not np.allclose(a.position, _no_measurement(forces).position, atol=1e-3)  # the measurements did act


def _no_measurement(forces: np.ndarray) -> object:
    f = _fusion()
    for k in range(len(forces)):
        state = f.predict(k * STEP, LEVEL, forces[k])
    return state


def test_a_measurement_older_than_the_history_is_dropped_and_counted() -> None:
    f = _fusion(history=10)
    for k in range(20):
        f.predict(k * STEP, LEVEL, HOVER)
    assert f.measure(0, np.zeros(3), np.eye(3)) is False
    assert f.late_dropped == 1


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"initial_sigma": 0.0}, "initial_sigma must be > 0"),
        ({"accel_noise": -1.0}, "accel_noise must be > 0"),
        ({"history": 0}, "history must be >= 1"),
    ],
)
def test_bad_settings(kw: dict[str, object], match: str) -> None:
    with pytest.raises(ControllerError, match=match):
        _fusion(**kw)


def test_bad_inputs() -> None:
    f = _fusion()
    with pytest.raises(ControllerError, match="no IMU sample yet"):
        f.state()
    f.predict(STEP, LEVEL, HOVER)
    with pytest.raises(ControllerError, match="must come in time order"):
        f.predict(STEP, LEVEL, HOVER)
    with pytest.raises(ControllerError, match="NaN or infinite acceleration"):
        f.predict(2 * STEP, LEVEL, np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ControllerError, match="comes before the IMU sample of its stamp"):
        f.measure(5 * STEP, np.zeros(3), np.eye(3))
    with pytest.raises(ControllerError, match="not positive definite"):
        f.measure(STEP, np.zeros(3), np.zeros((3, 3)))
    with pytest.raises(ControllerError, match="NaN or infinite value"):
        f.measure(STEP, np.array([np.inf, 0.0, 0.0]), np.eye(3))


def test_an_implausible_measurement_is_kept_out_by_the_gate() -> None:
    f = _fusion()
    f.predict(0, LEVEL, HOVER)
    assert f.measure(0, np.array([4.0, 2.0, 3.0]), np.eye(3) * 0.01**2) is False  # 3 m off, 1 cm sure
    assert f.rejected == 1 and f.state().position == pytest.approx([1.0, 2.0, 3.0])
    ungated = _fusion(gate=0.0)
    ungated.predict(0, LEVEL, HOVER)
    assert ungated.measure(0, np.array([4.0, 2.0, 3.0]), np.eye(3) * 0.01**2) is True


def test_the_gate_must_not_be_negative() -> None:
    with pytest.raises(ControllerError, match="gate must be >= 0"):
        _fusion(gate=-1.0)
