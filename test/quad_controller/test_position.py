"""The position loop (position.py): where the commanded thrust points, its limits, anti-windup, the
feed-forward through the attitude lag, and the disturbance observer.

Where the thrust points is checked in the world: R(roll, pitch, yaw) e3 of the commanded Euler
angles at the vehicle's yaw, with quad_msgs_bridge.rotations.euler_to_matrix (body FLU in world
ENU, ZYX), not with the controller's own trigonometry.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quad_controller.controller import Setpoint
from quad_controller.errors import ControllerError
from quad_controller.position import PositionController, PositionState
from quad_controller.position_gains import PositionGains, default_position_gains_path, load_position_gains
from quad_controller.reference import ReferencePoint
from quad_msgs_bridge.rotations import euler_to_matrix

G = 9.81
DT = 0.002
ZERO = (0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def gains() -> PositionGains:
    return load_position_gains(default_position_gains_path())


def ref(
    position: tuple[float, float, float] = (0.0, 0.0, 1.5),
    velocity: tuple[float, float, float] = ZERO,
    acceleration: tuple[float, float, float] = ZERO,
    yaw: float = 0.0,
) -> ReferencePoint:
    return ReferencePoint(position, velocity, acceleration, yaw)


def at(
    position: tuple[float, float, float] = (0.0, 0.0, 1.5),
    velocity: tuple[float, float, float] = ZERO,
    yaw: float = 0.0,
    thrust_axis: tuple[float, float, float] = (0.0, 0.0, 1.0),
) -> PositionState:
    return PositionState(position, velocity, yaw, thrust_axis)


def thrust_direction(sp: Setpoint, yaw: float) -> np.ndarray:
    """R e3 of the commanded roll and pitch at the vehicle's yaw: where the thrust points in the world."""
    return euler_to_matrix(sp.roll, sp.pitch, yaw) @ np.array([0.0, 0.0, 1.0])


def tilt(sp: Setpoint) -> float:
    return math.acos(min(1.0, float(thrust_direction(sp, 0.0)[2])))


def test_at_the_reference_at_rest_it_commands_level_and_the_reference_s_altitude_and_yaw(
    gains: PositionGains,
) -> None:
    for vehicle_yaw in (0.0, 1.0, -2.5):
        c = PositionController(gains, gravity=G)
        for _ in range(3):
            sp = c.update(ref((2.0, -1.0, 1.7), yaw=0.4), at((2.0, -1.0, 1.2), yaw=vehicle_yaw), DT)
        assert (sp.roll, sp.pitch) == (0.0, 0.0)
        assert (sp.z, sp.yaw) == (1.7, 0.4)  # z goes to the altitude loop as it is, whatever the vehicle's z


def test_an_error_ahead_pitches_the_nose_down_and_one_to_the_left_rolls_left_at_yaw_zero(gains: PositionGains) -> None:
    sp = PositionController(gains, gravity=G).update(ref((1.0, 0.0, 1.5)), at(), 0.0)
    assert sp.pitch > 0.0 and sp.roll == 0.0
    b3 = thrust_direction(sp, 0.0)
    assert b3[0] > 0.0 and b3[1] == pytest.approx(0.0, abs=1e-15)  # a positive pitch tips body z towards +x
    sp = PositionController(gains, gravity=G).update(ref((0.0, 1.0, 1.5)), at(), 0.0)
    assert sp.roll < 0.0 and sp.pitch == pytest.approx(0.0, abs=1e-15)
    b3 = thrust_direction(sp, 0.0)
    assert b3[1] > 0.0 and b3[0] == pytest.approx(0.0, abs=1e-15)  # a negative roll tips body z towards +y


def test_at_yaw_90_deg_an_error_in_world_x_is_a_roll(gains: PositionGains) -> None:
    yaw = math.pi / 2  # body x is world +y, body y is world -x
    sp = PositionController(gains, gravity=G).update(ref((1.0, 0.0, 1.5)), at(yaw=yaw), 0.0)
    assert sp.roll > 0.0 and sp.pitch == pytest.approx(0.0, abs=1e-15)
    b3 = thrust_direction(sp, yaw)
    assert b3[0] > 0.0 and b3[1] == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("vehicle_yaw_deg", [-170.0, -90.0, -30.0, 0.0, 45.0, 90.0, 135.0, 180.0])
def test_the_thrust_points_towards_the_error_in_the_world_whatever_the_vehicle_s_yaw(
    gains: PositionGains, vehicle_yaw_deg: float
) -> None:
    yaw = math.radians(vehicle_yaw_deg)
    for error_deg in range(0, 360, 30):
        e = 0.5 * np.array([math.cos(math.radians(error_deg)), math.sin(math.radians(error_deg))])
        c = PositionController(gains, gravity=G)
        # The reference's yaw is another one: roll and pitch are taken in the vehicle's own heading frame.
        sp = c.update(ref((1.0 + e[0], -2.0 + e[1], 1.5), yaw=0.7), at((1.0, -2.0, 1.5), yaw=yaw), 0.0)
        b3 = thrust_direction(sp, yaw)
        horizontal = b3[:2] / np.linalg.norm(b3[:2])
        np.testing.assert_allclose(horizontal, e / np.linalg.norm(e), atol=1e-12, err_msg=f"error {error_deg} deg")
        # And its size: the horizontal acceleration g b3_xy / b3_z is the cascade's vel_kp kp e.
        np.testing.assert_allclose(G * b3[:2] / b3[2], gains.vel_kp * gains.kp * e, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(G * b3[:2] / b3[2], c.acceleration_setpoint, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("size", [3.0, 50.0, 1e6])
def test_the_tilt_never_exceeds_max_tilt_however_large_the_error(gains: PositionGains, size: float) -> None:
    for angle in np.linspace(0.0, 2 * math.pi, 13):
        e = (size * math.cos(angle), size * math.sin(angle), 0.0)
        for velocity in (ZERO, (-20.0 * math.cos(angle), -20.0 * math.sin(angle), 0.0), (5.0, -5.0, 0.0)):
            c = PositionController(gains, gravity=G)
            sp = c.update(ref(e, acceleration=(size, -size, 0.0)), at((0.0, 0.0, 1.5), velocity), 0.0)
            assert tilt(sp) <= gains.max_tilt + 1e-12
            assert c.saturated or size < 10.0  # a 3 m error may meet a velocity that cancels it
            if c.saturated:
                assert tilt(sp) == pytest.approx(gains.max_tilt, rel=1e-12)


def test_the_tilt_limit_holds_when_the_reference_falls_faster_than_gravity(gains: PositionGains) -> None:
    c = PositionController(gains, gravity=G)
    sp = c.update(ref((5.0, 0.0, 1.5), acceleration=(0.0, 0.0, -30.0)), at(), 0.0)
    assert thrust_direction(sp, 0.0)[2] > 0.0  # still points up
    assert tilt(sp) == pytest.approx(gains.max_tilt, rel=1e-12)


def test_the_velocity_setpoint_is_kp_times_the_error_plus_the_reference_s_and_at_most_max_speed(
    gains: PositionGains,
) -> None:
    c = PositionController(gains, gravity=G)
    c.update(ref((0.4, -0.2, 1.5), velocity=(0.3, 0.1, 0.0)), at(), 0.0)
    assert c.velocity_setpoint == pytest.approx((gains.kp * 0.4 + 0.3, -gains.kp * 0.2 + 0.1), rel=1e-12)
    for e in ((100.0, 0.0), (-3.0, 4.0), (1e5, 1e5)):
        c = PositionController(gains, gravity=G)
        c.update(ref((e[0], e[1], 1.5), velocity=(2.0, 2.0, 0.0)), at(), 0.0)
        speed = math.hypot(*c.velocity_setpoint)
        assert speed <= gains.max_speed * (1 + 1e-12)
        assert speed == pytest.approx(gains.max_speed, rel=1e-12)
    off = PositionController(dataclasses.replace(gains, velocity_feedforward=False), gravity=G)
    off.update(ref((0.4, -0.2, 1.5), velocity=(0.3, 0.1, 0.0)), at(), 0.0)
    assert off.velocity_setpoint == pytest.approx((gains.kp * 0.4, -gains.kp * 0.2), rel=1e-12)


def test_the_integral_does_not_grow_while_the_output_is_saturated_outwards(gains: PositionGains) -> None:
    c = PositionController(gains, gravity=G)
    for _ in range(500):
        c.update(ref((100.0, 50.0, 1.5)), at(), DT)
        assert c.saturated
    assert c.integral == [0.0, 0.0]
    # Unsaturated, it integrates the velocity error: int (v_sp - v) dt.
    c = PositionController(gains, gravity=G)
    c.update(ref((0.1, -0.2, 1.5)), at(velocity=(0.05, 0.0, 0.0)), 0.0)
    for k in range(1, 11):
        c.update(ref((0.1, -0.2, 1.5)), at(velocity=(0.05, 0.0, 0.0)), DT)
        assert not c.saturated
        assert c.integral == pytest.approx([k * DT * (gains.kp * 0.1 - 0.05), k * DT * gains.kp * -0.2], rel=1e-9)


def test_saturated_with_the_error_pointing_back_in_it_integrates(gains: PositionGains) -> None:
    # The reference's acceleration saturates the output towards +x while the velocity error points to -x.
    c = PositionController(dataclasses.replace(gains, attitude_lag_feedforward=False), gravity=G)
    c.update(ref(acceleration=(30.0, 0.0, 0.0)), at(velocity=(0.5, 0.0, 0.0)), 0.0)
    c.update(ref(acceleration=(30.0, 0.0, 0.0)), at(velocity=(0.5, 0.0, 0.0)), DT)
    assert c.saturated and c.acceleration_setpoint[0] > 0.0
    assert c.integral == pytest.approx([-0.5 * DT, 0.0], rel=1e-12)


def test_the_integral_is_bounded(gains: PositionGains) -> None:
    c = PositionController(gains, gravity=G)
    for _ in range(300):
        c.update(ref((0.1, 0.0, 1.5)), at(), 0.1)
    assert c.integral == [gains.vel_integral_limit, 0.0]
    unbounded = PositionController(dataclasses.replace(gains, vel_integral_limit=None), gravity=G)
    for _ in range(300):
        unbounded.update(ref((0.1, 0.0, 1.5)), at(), 0.1)
    assert unbounded.integral[0] == pytest.approx(300 * 0.1 * gains.kp * 0.1, rel=1e-9)


def test_set_gains_keeps_the_integral_and_reset_clears_everything(gains: PositionGains) -> None:
    c = PositionController(gains, gravity=G)
    for _ in range(5):
        c.update(ref((0.1, 0.0, 1.5)), at(thrust_axis=(0.1, 0.0, 0.995)), DT)
    kept = list(c.integral)
    assert kept[0] > 0.0
    c.set_gains(dataclasses.replace(gains, kp=2.0))
    assert c.integral == kept
    c.reset()
    assert c.integral == [0.0, 0.0] and c.disturbance == (0.0, 0.0) and not c.saturated


@pytest.mark.parametrize("az", [0.0, 2.0, -3.0])
def test_with_no_error_the_thrust_s_horizontal_acceleration_is_the_reference_s(gains: PositionGains, az: float) -> None:
    no_lag = dataclasses.replace(gains, attitude_lag_feedforward=False)
    for yaw in (0.0, 2.0):
        c = PositionController(no_lag, gravity=G)
        a_ref = (1.2, -0.7, az)
        sp = c.update(ref((1.0, 2.0, 1.5), (0.5, 0.2, 0.0), a_ref), at((1.0, 2.0, 1.5), (0.5, 0.2, 0.0), yaw), DT)
        b3 = thrust_direction(sp, yaw)
        # The thrust along b3 that holds the vertical acceleration g + a_z gives (g + a_z) b3_xy / b3_z sideways.
        np.testing.assert_allclose((G + az) * b3[:2] / b3[2], a_ref[:2], rtol=1e-12)
    off = PositionController(dataclasses.replace(gains, acceleration_feedforward=False), gravity=G)
    sp = off.update(ref(acceleration=(1.2, -0.7, az)), at(), DT)
    assert (sp.roll, sp.pitch) == (0.0, 0.0)


def test_the_lag_feed_forward_is_two_damping_over_wn_jerk_plus_snap_over_wn_squared(gains: PositionGains) -> None:
    """A reference acceleration a(t) = a0 + j t + s t^2 / 2, sampled every DT: its jerk and snap are j + s t and s."""
    wn, damping = gains.lag_natural_frequency, gains.lag_damping
    assert (wn, damping) == (5.0, 0.6)
    c_jerk, c_snap = 2 * damping / wn, 1 / wn**2
    a0, j, s = np.array([0.3, -0.2]), np.array([0.8, 0.5]), np.array([-1.5, 2.0])
    c = PositionController(gains, gravity=G)
    for k in range(40):
        t = k * DT
        a = a0 + j * t + s * t * t / 2
        c.update(ref(acceleration=(a[0], a[1], 0.0)), at(), DT if k else 0.0)
        lag = np.array(c.feedforward) - a
        if k == 0:  # no difference yet
            np.testing.assert_allclose(lag, 0.0, atol=1e-15)
        elif k == 1:  # a jerk, not yet a snap
            np.testing.assert_allclose(lag, c_jerk * (j + s * DT / 2), rtol=1e-6)
        else:  # the backward difference's jerk is the jerk half a step back
            np.testing.assert_allclose(lag, c_jerk * (j + s * (t - DT / 2)) + c_snap * s, rtol=1e-6)
    # Without the lag's inverse, the feed-forward is the reference's acceleration alone.
    plain = PositionController(dataclasses.replace(gains, attitude_lag_feedforward=False), gravity=G)
    for k in range(5):
        t = k * DT
        a = a0 + j * t + s * t * t / 2
        plain.update(ref(acceleration=(a[0], a[1], 0.0)), at(), DT if k else 0.0)
        np.testing.assert_allclose(plain.feedforward, a, rtol=1e-15)


def feed_push(c: PositionController, push: np.ndarray, b3: np.ndarray, steps: int, az: float = 0.0) -> None:
    """Vehicle states whose acceleration is the thrust's along b3 (holding a_z) plus a constant ``push``."""
    measured = np.array([*((G + az) * b3[:2] / b3[2] + push), az])
    v = np.zeros(3)
    for k in range(steps + 1):
        c.update(ref(), at(velocity=(v[0], v[1], v[2]), thrust_axis=(b3[0], b3[1], b3[2])), DT if k else 0.0)
        v = v + measured * DT


@pytest.mark.parametrize(("roll", "pitch", "az"), [(0.0, 0.0, 0.0), (0.15, -0.25, 0.0), (-0.3, 0.1, 1.5)])
def test_the_disturbance_observer_converges_to_a_constant_push_with_its_time_constant(
    gains: PositionGains, roll: float, pitch: float, az: float
) -> None:
    push = np.array([0.6, -0.3])
    b3 = euler_to_matrix(roll, pitch, 0.8) @ np.array([0.0, 0.0, 1.0])
    tau = gains.observer_time_constant
    one_tau = round(tau / DT)
    c = PositionController(gains, gravity=G)
    feed_push(c, push, b3, one_tau, az)
    # A first-order lag: after one time constant 1 - (tau / (tau + dt))^n of the push, about 1 - 1/e.
    share = 1 - (tau / (tau + DT)) ** one_tau
    np.testing.assert_allclose(c.disturbance, share * push, rtol=1e-6)
    assert share == pytest.approx(1 - math.exp(-1), rel=0.01)
    c = PositionController(gains, gravity=G)
    feed_push(c, push, b3, 5 * one_tau, az)
    np.testing.assert_allclose(c.disturbance, push, rtol=0.01)


def test_the_disturbance_is_taken_out_of_the_acceleration_setpoint(gains: PositionGains) -> None:
    push, b3 = np.array([0.6, -0.3]), np.array([0.0, 0.0, 1.0])
    on = PositionController(gains, gravity=G)
    off = PositionController(dataclasses.replace(gains, disturbance_observer=False), gravity=G)
    feed_push(on, push, b3, 500)
    feed_push(off, push, b3, 500)
    assert off.disturbance == (0.0, 0.0)
    assert not on.saturated and not off.saturated
    np.testing.assert_allclose(
        np.array(on.acceleration_setpoint) - off.acceleration_setpoint, -np.array(on.disturbance), atol=1e-12
    )


def test_tipped_over_the_observer_keeps_its_estimate(gains: PositionGains) -> None:
    c = PositionController(gains, gravity=G)
    feed_push(c, np.array([0.6, -0.3]), np.array([0.0, 0.0, 1.0]), 500)
    before = c.disturbance
    # Body z nearly horizontal: (g + a_z) / b3_z means nothing; the estimate holds.
    c.update(ref(), at(velocity=(5.0, 5.0, -1.0), thrust_axis=(1.0, 0.0, 0.05)), DT)
    c.update(ref(), at(velocity=(9.0, 2.0, -3.0), thrust_axis=(1.0, 0.0, 0.05)), DT)
    assert c.disturbance == before


def test_the_velocity_d_term_acts_on_the_acceleration_error(gains: PositionGains) -> None:
    g = dataclasses.replace(gains, vel_kd=0.5, vel_ki=0.0, disturbance_observer=False, attitude_lag_feedforward=False)
    c = PositionController(g, gravity=G)
    c.update(ref(acceleration=(1.0, 0.0, 0.0)), at(), 0.0)
    c.update(ref(acceleration=(1.0, 0.0, 0.0)), at(velocity=(0.002, 0.004, 0.0)), DT)  # measured (1, 2) m/s^2
    expected_x = g.vel_kp * -0.002 + 0.5 * (1.0 - 1.0) + 1.0
    expected_y = g.vel_kp * -0.004 + 0.5 * (0.0 - 2.0)
    assert c.acceleration_setpoint == pytest.approx((expected_x, expected_y), rel=1e-9)


def test_dt_zero_differences_nothing_and_integrates_nothing(gains: PositionGains) -> None:
    c = PositionController(gains, gravity=G)
    c.update(ref((0.1, 0.0, 1.5), acceleration=(0.5, 0.0, 0.0)), at(), 0.0)
    c.update(ref((0.1, 0.0, 1.5), acceleration=(2.5, 0.0, 0.0)), at(velocity=(1.0, 0.0, 0.0)), 0.0)
    assert c.integral == [0.0, 0.0] and c.disturbance == (0.0, 0.0)
    assert c.feedforward == (2.5, 0.0)  # no jerk from a zero dt


@pytest.mark.parametrize("dt", [-0.001, math.nan, math.inf, True, "0.002", None])
def test_a_bad_dt_is_refused(gains: PositionGains, dt: object) -> None:
    c = PositionController(gains, gravity=G)
    with pytest.raises(ControllerError, match=r"dt must be a finite number >= 0 s, got"):
        c.update(ref(), at(), dt)  # type: ignore[arg-type]


def test_a_bad_reference_state_or_gravity_is_refused(gains: PositionGains) -> None:
    c = PositionController(gains, gravity=G)
    for bad in (ref((math.nan, 0.0, 1.0)), ref(velocity=(0.0, math.inf, 0.0)), ref(acceleration=(0.0, 0.0, math.nan))):
        with pytest.raises(ControllerError, match="the reference holds NaN or Inf"):
            c.update(bad, at(), DT)
    with pytest.raises(ControllerError, match="the reference holds NaN or Inf"):
        c.update(ref(yaw=math.nan), at(), DT)
    with pytest.raises(ControllerError, match=r"PositionState must hold finite numbers, got \(0\.0, nan"):
        PositionState((0.0, math.nan, 1.0), ZERO, 0.0)
    with pytest.raises(ControllerError, match="PositionState must hold finite numbers"):
        PositionState((0.0, 0.0, 1.0), ZERO, 0.0, (0.0, 0.0, math.inf))
    for gravity in (0.0, -9.81, math.nan):
        with pytest.raises(ControllerError, match=r"gravity must be a finite number > 0 m/s\^2"):
            PositionController(gains, gravity=gravity)
