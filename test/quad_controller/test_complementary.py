import math

import numpy as np
import pytest

from quad_controller.complementary import Attitude, ComplementaryFilter
from quad_controller.errors import ControllerError
from quad_msgs_bridge.rotations import euler_rates, euler_to_matrix, quaternion_to_euler, wrap_angle

G = 9.81


def accel_for(roll: float, pitch: float) -> np.ndarray:
    """Specific force at rest: R^T (0, 0, +g)."""
    return euler_to_matrix(roll, pitch, 0.0).T @ np.array([0.0, 0.0, G])


def test_first_sample_initialises_from_accelerometer() -> None:
    f = ComplementaryFilter(time_constant=1.0)
    att = f.update(np.array([5.0, 5.0, 5.0]), accel_for(0.3, -0.2), 0.01)
    assert att.roll == pytest.approx(0.3)
    assert att.pitch == pytest.approx(-0.2)
    assert att.yaw == 0.0
    assert f.attitude == att


def test_matches_equation_by_hand_roll() -> None:
    tau = 0.1
    f = ComplementaryFilter(time_constant=tau)
    f.update(np.zeros(3), np.array([0.0, 0.0, G]), 0.0)  # level start
    roll = 0.0
    # (gyro p, accelerometer roll, dt): dt varies, as with a jittery stream.
    for p, acc_roll, dt in ((0.5, 0.1, 0.002), (0.2, 0.12, 0.004), (-0.3, 0.05, 0.001), (0.0, -0.1, 0.01)):
        alpha = tau / (tau + dt)
        roll = alpha * (roll + p * dt) + (1.0 - alpha) * acc_roll
        fy, fz = G * math.sin(acc_roll), G * math.cos(acc_roll)
        att = f.update(np.array([p, 0.0, 0.0]), np.array([0.0, fy, fz]), dt)
        assert att.roll == pytest.approx(roll, abs=1e-12)
        assert att.pitch == pytest.approx(0.0, abs=1e-12)
    # Spot-check one alpha by hand: tau 0.1, dt 0.002 -> 0.1 / 0.102.
    assert f.alpha(0.002) == pytest.approx(0.98039215686, rel=1e-10)


def test_matches_equation_by_hand_pitch() -> None:
    tau = 0.5
    f = ComplementaryFilter(time_constant=tau)
    f.update(np.zeros(3), np.array([0.0, 0.0, G]), 0.0)
    pitch = 0.0
    for q, acc_pitch, dt in ((1.0, 0.2, 0.002), (0.5, 0.25, 0.002), (-1.0, 0.1, 0.005)):
        alpha = tau / (tau + dt)
        pitch = alpha * (pitch + q * dt) + (1.0 - alpha) * acc_pitch
        # pitch from atan2(-fx, sqrt(fy^2 + fz^2)): fx = -g sin(pitch)
        accel = np.array([-G * math.sin(acc_pitch), 0.0, G * math.cos(acc_pitch)])
        att = f.update(np.array([0.0, q, 0.0]), accel, dt)
        assert att.pitch == pytest.approx(pitch, abs=1e-12)
        assert att.roll == pytest.approx(0.0, abs=1e-12)


def test_pure_gyro_integration_with_huge_tau() -> None:
    f = ComplementaryFilter(time_constant=1e12)
    f.update(np.zeros(3), np.array([0.0, 0.0, G]), 0.0)
    for _ in range(100):
        att = f.update(np.array([0.2, 0.0, 0.0]), np.array([0.0, 0.0, G]), 0.01)
    assert att.roll == pytest.approx(0.2, rel=1e-9)  # 1 s at 0.2 rad/s, accelerometer ignored

    # All axes at once: forward-Euler of the Euler-rate kinematics, written out here.
    f = ComplementaryFilter(time_constant=1e12)
    f.update(np.zeros(3), np.array([0.0, 0.0, G]), 0.0)
    phi = theta = psi = 0.0
    p, q, r, dt = 0.2, -0.1, 0.3, 0.01
    for _ in range(100):
        att = f.update(np.array([p, q, r]), np.array([0.0, 0.0, G]), dt)
        phi, theta, psi = (
            phi + dt * (p + math.tan(theta) * (math.sin(phi) * q + math.cos(phi) * r)),
            theta + dt * (math.cos(phi) * q - math.sin(phi) * r),
            psi + dt * (math.sin(phi) * q + math.cos(phi) * r) / math.cos(theta),
        )
    assert (att.roll, att.pitch, att.yaw) == pytest.approx((phi, theta, psi), abs=1e-6)


def test_euler_rate_kinematics_used() -> None:
    # At pitch 30 deg a pure body yaw rate r moves roll at tan(30 deg) r (paper sec. III).
    f = ComplementaryFilter(time_constant=1e12)
    f.update(np.zeros(3), accel_for(0.0, math.radians(30.0)), 0.0)
    att = f.update(np.array([0.0, 0.0, 0.1]), accel_for(0.0, math.radians(30.0)), 0.001)
    assert att.roll == pytest.approx(math.tan(math.radians(30.0)) * 0.1 * 0.001, rel=1e-9)
    assert att.yaw == pytest.approx(0.1 / math.cos(math.radians(30.0)) * 0.001, rel=1e-9)
    np.testing.assert_allclose(euler_rates(0.0, 0.0, np.array([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0])


# alpha = tau / (tau + dt) matches exp(-dt / tau) to first order: within 1 % at t = tau while dt <= tau / 50.
@pytest.mark.parametrize("dt", [0.001, 0.002, 0.01])
def test_converges_with_time_constant(dt: float) -> None:
    tau, target = 0.5, 0.2
    f = ComplementaryFilter(time_constant=tau)
    f.update(np.zeros(3), np.array([0.0, 0.0, G]), 0.0)
    for _ in range(round(tau / dt)):
        att = f.update(np.zeros(3), accel_for(target, 0.0), dt)
    expected = 1.0 - math.exp(-1.0)
    assert att.roll / target == pytest.approx(expected, rel=0.01)


def test_zero_dt_keeps_estimate_and_free_fall_uses_gyro_only() -> None:
    f = ComplementaryFilter(time_constant=0.1)
    f.update(np.zeros(3), accel_for(0.1, 0.0), 0.0)
    assert f.update(np.ones(3), accel_for(0.5, 0.0), 0.0).roll == pytest.approx(0.1)
    att = f.update(np.array([1.0, 0.0, 0.0]), np.zeros(3), 0.01)
    assert att.roll == pytest.approx(0.11)
    f.reset()
    assert not f.initialised


def test_roll_blend_across_pi() -> None:
    f = ComplementaryFilter(time_constant=0.01)
    f.update(np.zeros(3), accel_for(math.pi - 0.01, 0.0), 0.0)
    att = f.update(np.zeros(3), accel_for(-math.pi + 0.01, 0.0), 1.0)
    assert abs(att.roll) > 3.1  # stayed near +-pi, not blended through 0


def test_quaternion_conventions() -> None:
    s = math.sqrt(0.5)
    np.testing.assert_allclose(Attitude(0.0, 0.0, math.pi / 2).quaternion(), [0, 0, s, s], atol=1e-12)
    np.testing.assert_allclose(Attitude(math.pi / 2, 0.0, 0.0).quaternion(), [s, 0, 0, s], atol=1e-12)
    np.testing.assert_allclose(Attitude(0.0, math.pi / 2, 0.0).quaternion(), [0, s, 0, s], atol=1e-12)
    a = Attitude(0.1, -0.2, 2.5)
    back = Attitude.from_quaternion(a.quaternion())
    assert (back.roll, back.pitch, back.yaw) == pytest.approx((0.1, -0.2, 2.5))
    # The quaternion's rotation matches R = Rz Ry Rx.
    x, y, z, w = a.quaternion()
    r_q = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    np.testing.assert_allclose(r_q, euler_to_matrix(0.1, -0.2, 2.5), atol=1e-12)
    assert quaternion_to_euler(np.array([0.0, 0.0, 0.0, 2.0])) == (0.0, 0.0, 0.0)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


@pytest.mark.parametrize("tau", [0.0, -1.0, math.nan, math.inf])
def test_bad_time_constant(tau: float) -> None:
    with pytest.raises(ControllerError, match="time_constant must be a finite number > 0"):
        ComplementaryFilter(time_constant=tau)


def test_bad_inputs() -> None:
    f = ComplementaryFilter(time_constant=1.0)
    with pytest.raises(ControllerError, match="no estimate before its first update"):
        _ = f.attitude
    with pytest.raises(ControllerError, match="dt must be a finite number >= 0"):
        f.update(np.zeros(3), np.array([0.0, 0.0, G]), -0.001)
    with pytest.raises(ControllerError, match="dt must be a finite number >= 0"):
        f.update(np.zeros(3), np.array([0.0, 0.0, G]), math.nan)
    with pytest.raises(ControllerError, match="gyro must be finite"):
        f.update(np.array([0.0, math.nan, 0.0]), np.array([0.0, 0.0, G]), 0.01)
    with pytest.raises(ControllerError, match="accel must be finite"):
        f.update(np.zeros(3), np.array([0.0, 0.0, math.inf]), 0.01)
    with pytest.raises(ControllerError, match=r"accel must have shape \(3,\)"):
        f.update(np.zeros(3), np.zeros(2), 0.01)
    with pytest.raises(ControllerError, match="quaternion must be 4 finite numbers"):
        Attitude.from_quaternion(np.zeros(4))


# -- the acceleration compensation (world_acceleration) -----------------------------------------

E3 = np.array([0.0, 0.0, 1.0])


def coordinated_turn(centre_bearing: float, *, speed: float = 2.0, radius: float = 1.0):
    """A steady level turn: the true attitude, and per step (gyro, specific force, world acceleration).

    The vehicle flies a circle at ``speed`` with its yaw turning at the circle's rate, the
    centre at ``centre_bearing`` from its nose; its thrust holds the centripetal acceleration and
    gravity: body z along a + g e3. The IMU reads f = R^T (a + g e3) and gyro = R^T omega.
    """
    omega = speed / radius
    # Where the centre is, seen from the vehicle at yaw 0: the centripetal acceleration's direction.
    inward = np.array([math.cos(centre_bearing), math.sin(centre_bearing), 0.0])
    a0 = speed**2 / radius * inward
    pitch = math.atan2(a0[0], G)
    roll = math.atan2(-a0[1], math.hypot(a0[0], G))
    thrust = a0 + G * E3
    np.testing.assert_allclose(euler_to_matrix(roll, pitch, 0.0) @ E3, thrust / np.linalg.norm(thrust), atol=1e-12)

    def sample(t: float) -> tuple[np.ndarray, tuple, tuple, tuple]:
        yaw = omega * t
        R = euler_to_matrix(roll, pitch, yaw)
        a = euler_to_matrix(0.0, 0.0, yaw) @ a0  # turns with the vehicle
        return R, tuple(R.T @ (omega * E3)), tuple(R.T @ (a + G * E3)), tuple(a)

    return roll, pitch, sample


def body_z_error(att: Attitude, R: np.ndarray) -> float:
    """rad between the estimate's body z and the true one."""
    estimate = euler_to_matrix(att.roll, att.pitch, att.yaw) @ E3
    return math.asin(min(1.0, float(np.linalg.norm(np.cross(estimate, R @ E3)))))  # asin: exact near 0


@pytest.mark.parametrize("bearing_deg", [180.0, 90.0, -45.0, 135.0])
def test_in_a_steady_turn_the_compensated_filter_stays_at_the_true_tilt_and_the_paper_s_drifts_to_level(
    bearing_deg: float,
) -> None:
    roll, pitch, sample = coordinated_turn(math.radians(bearing_deg))
    true_tilt = math.acos(math.cos(roll) * math.cos(pitch))
    assert math.degrees(true_tilt) == pytest.approx(22.18, abs=0.01)  # atan(4 / 9.81)
    tau, dt = 0.5, 0.002
    plain, compensated = ComplementaryFilter(time_constant=tau), ComplementaryFilter(time_constant=tau)
    R0 = euler_to_matrix(roll, pitch, 0.0)
    for f in (plain, compensated):  # both start at the truth
        f.update(np.zeros(3), R0.T @ (G * E3), 0.0)
    for k in range(1, round(5 * tau / dt) + 1):
        R, gyro, accel, a = sample(k * dt)
        p = plain.update(gyro, accel, dt)
        c = compensated.update(gyro, accel, dt, world_acceleration=a)
        assert body_z_error(c, R) < 1e-9, k
        assert (c.roll, c.pitch) == pytest.approx((roll, pitch), abs=1e-9)
    # The accelerometer reads the thrust alone (along body z): "level", and the paper's filter believes it.
    estimated_tilt = math.acos(math.cos(p.roll) * math.cos(p.pitch))
    assert estimated_tilt < true_tilt - math.radians(4.0)
    assert body_z_error(p, R) > math.radians(5.0)
    assert c.yaw == pytest.approx(wrap_angle(2.0 * 5 * tau), abs=1e-9)


def test_in_a_steady_turn_the_compensated_filter_finds_the_true_tilt_from_a_level_start() -> None:
    _, _, sample = coordinated_turn(math.radians(60.0))
    tau, dt = 0.2, 0.002
    f = ComplementaryFilter(time_constant=tau)
    _, _, accel, _ = sample(0.0)
    assert f.update(np.zeros(3), accel, 0.0).roll == pytest.approx(0.0, abs=1e-12)  # the first sample says level
    errors = []
    for k in range(1, round(10 * tau / dt) + 1):
        R, gyro, accel, a = sample(k * dt)
        errors.append(body_z_error(f.update(gyro, accel, dt, world_acceleration=a), R))
    assert errors[0] > math.radians(20.0)
    assert errors[round(tau / dt)] < 0.5 * errors[0]
    assert errors[-1] < 0.02 * errors[0]
    # What is left is the yaw's: gyro-only, it picked up an error while the tilt was wrong, and
    # R^T a turns a by that error, at most |a| / g rad of tilt per rad of yaw (a = 4 m/s^2 here).
    yaw_error = abs(wrap_angle(f.attitude.yaw - 2.0 * k * dt))
    assert 0.0 < errors[-1] <= 4.0 / G * yaw_error


def test_without_world_acceleration_the_filter_is_the_paper_s_to_the_bit() -> None:
    """The paper's flight depends on it: None, or no argument, is the filter as it was before the compensation.

    The hex values are what the filter gave for this sequence before world_acceleration existed.
    """

    def sequence() -> list[tuple[tuple[float, float, float], tuple[float, float, float], float]]:
        out = []
        for k in range(400):
            t = k * 0.002
            gyro = (0.3 * math.sin(3.1 * t), -0.2 * math.cos(1.7 * t), 0.5 * math.sin(0.9 * t + 0.4))
            accel = (1.5 * math.sin(2.3 * t) - 0.4, 0.8 * math.cos(1.1 * t), 9.81 + 0.6 * math.sin(5.0 * t))
            out.append((gyro, accel, 0.0 if k == 0 else (0.002 if k % 7 else 0.003)))
        return out

    old, none = ComplementaryFilter(time_constant=0.098), ComplementaryFilter(time_constant=0.098)
    for gyro, accel, dt in sequence():
        a = old.update(gyro, accel, dt)
        b = none.update(gyro, accel, dt, world_acceleration=None)
        assert a == b
    assert [v.hex() for v in (a.roll, a.pitch, a.yaw)] == [
        "0x1.3b55d45eca0a0p-4",
        "-0x1.efa75b67062e0p-4",
        "0x1.1bfb7be44e310p-2",
    ]
    # A zero acceleration takes nothing out.
    zero = ComplementaryFilter(time_constant=0.098)
    for gyro, accel, dt in sequence():
        c = zero.update(gyro, accel, dt, world_acceleration=(0.0, 0.0, 0.0))
    assert (c.roll, c.pitch, c.yaw) == pytest.approx((a.roll, a.pitch, a.yaw), abs=1e-15)


def test_a_bad_world_acceleration_is_refused() -> None:
    f = ComplementaryFilter(time_constant=1.0)
    f.update(np.zeros(3), np.array([0.0, 0.0, G]), 0.0)
    with pytest.raises(ControllerError, match="world_acceleration must be finite"):
        f.update(np.zeros(3), np.array([0.0, 0.0, G]), 0.01, world_acceleration=(0.0, math.nan, 0.0))
    with pytest.raises(ControllerError, match=r"world_acceleration must have shape \(3,\)"):
        f.update(np.zeros(3), np.array([0.0, 0.0, G]), 0.01, world_acceleration=(0.0, 0.0))
