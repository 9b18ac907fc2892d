"""The bundled references (trajectories.py): the circle's and the figure eight's geometry and timing, the
smooth start, the derivatives against finite differences, RotorS's waypoint timing and the smoothed waypoints.

The expected values are the curves' own equations, written again here (the degree-7 smoothstep
as 35 u^4 - 84 u^5 + 70 u^6 - 20 u^7), not the module's code.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from quad_controller.errors import ControllerError
from quad_controller.min_snap import minimum_snap
from quad_controller.reference import Reference
from quad_controller.trajectories import (
    MinimumSnap,
    PeriodicCurve,
    Waypoint,
    WaypointSteps,
    circle,
    figure_eight,
    phase,
    smoothed,
)

CENTER = (0.5, -1.0)
RADIUS, ALTITUDE, SPEED, RAMP, DURATION = 1.5, 2.0, 1.2, 2.0, 30.0


def smoothstep(u: float) -> float:
    return 35 * u**4 - 84 * u**5 + 70 * u**6 - 20 * u**7


def make_circle(*, clockwise: bool = False, duration: float = DURATION) -> PeriodicCurve:
    return circle(
        center=CENTER,
        radius=RADIUS,
        altitude=ALTITUDE,
        speed=SPEED,
        clockwise=clockwise,
        ramp=RAMP,
        duration=duration,
        yaw=0.3,
    )


def make_eight() -> PeriodicCurve:
    return figure_eight(center=CENTER, width=3.0, altitude=ALTITUDE, speed=SPEED, ramp=RAMP, duration=DURATION)


def arr(v: object) -> np.ndarray:
    return np.array(v, dtype=float)


TIMES = [0.0, 0.05, 0.5, 1.0, 1.7, 1.999, 2.0, 2.001, 3.3, 7.9, 12.25, 29.0]


# -- the phase ----------------------------------------------------------------------------------


def test_the_phase_ramps_from_rest_along_the_smoothstep_and_then_runs_at_its_rate() -> None:
    rate, ramp = 0.8, 2.0
    assert phase(0.0, rate, ramp) == (0.0, 0.0, 0.0, 0.0, 0.0)
    assert phase(-1.0, rate, ramp) == (0.0, 0.0, 0.0, 0.0, 0.0)
    for t in (0.1, 0.7, 1.0, 1.6, 1.99):
        assert phase(t, rate, ramp)[1] == pytest.approx(rate * smoothstep(t / ramp), rel=1e-12)
    # The smoothstep is symmetric: after the ramp the phase is rate (t - ramp / 2).
    for t in (2.0, 2.5, 10.0):
        assert phase(t, rate, ramp) == pytest.approx((rate * (t - 1.0), rate, 0.0, 0.0, 0.0), abs=1e-12)


def test_the_phase_and_its_derivatives_are_continuous_at_the_ramp_s_end() -> None:
    rate, ramp, eps = 0.8, 2.0, 1e-9
    before, after = phase(ramp - eps, rate, ramp), phase(ramp + eps, rate, ramp)
    assert before == pytest.approx(after, abs=1e-6)


def test_the_phase_s_derivatives_are_its_finite_differences() -> None:
    rate, ramp, h = -1.3, 2.0, 1e-5
    for t in (0.2, 0.9, 1.5, 1.95):
        d = phase(t, rate, ramp)
        lo, hi = phase(t - h, rate, ramp), phase(t + h, rate, ramp)
        for k in range(4):
            assert (hi[k] - lo[k]) / (2 * h) == pytest.approx(d[k + 1], rel=1e-6, abs=1e-6), (t, k)


# -- the circle ---------------------------------------------------------------------------------


def test_the_circle_is_exact_radius_centre_and_altitude() -> None:
    c = make_circle()
    assert c.at(0.0).position == pytest.approx((CENTER[0] + RADIUS, CENTER[1], ALTITUDE), abs=1e-12)
    for t in TIMES:
        x, y, z = c.at(t).position
        assert math.hypot(x - CENTER[0], y - CENTER[1]) == pytest.approx(RADIUS, abs=1e-12), t
        assert z == ALTITUDE
        d = c.derivatives(t, 4)
        assert [v[2] for v in d[1:]] == [0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize(("clockwise", "sign"), [(False, 1.0), (True, -1.0)])
def test_counter_clockwise_turns_left_around_the_centre_and_clockwise_right(clockwise: bool, sign: float) -> None:
    c = make_circle(clockwise=clockwise)
    for t in TIMES[1:]:
        (x, y, _), (vx, vy, _) = c.at(t).position, c.at(t).velocity
        momentum = (x - CENTER[0]) * vy - (y - CENTER[1]) * vx  # z of r x v, per unit mass
        assert sign * momentum > 0.0, t
    # After the ramp: r^2 omega exactly.
    (x, y, _), (vx, vy, _) = c.at(10.0).position, c.at(10.0).velocity
    assert (x - CENTER[0]) * vy - (y - CENTER[1]) * vx == pytest.approx(sign * RADIUS * SPEED, rel=1e-12)


def test_the_circle_starts_at_rest_and_reaches_its_speed_at_the_end_of_the_ramp() -> None:
    c = make_circle()
    start = c.derivatives(0.0, 4)
    assert start[1:4] == [(0.0, 0.0, 0.0)] * 3  # velocity, acceleration and jerk: zero
    for t in (0.3, 1.0, 1.8):
        assert np.linalg.norm(arr(c.at(t).velocity)) == pytest.approx(SPEED * smoothstep(t / RAMP), rel=1e-12)
    speeds = [np.linalg.norm(arr(c.at(t).velocity)) for t in np.linspace(0.0, RAMP, 41)]
    assert all(b >= a for a, b in itertools.pairwise(speeds))  # it only speeds up
    for t in (2.0, 2.4, 5.0, 17.3, 29.9):
        assert np.linalg.norm(arr(c.at(t).velocity)) == pytest.approx(SPEED, rel=1e-12), t


@pytest.mark.parametrize("clockwise", [False, True])
def test_after_the_ramp_the_circle_is_its_own_equation_delayed_by_half_the_ramp(clockwise: bool) -> None:
    c = make_circle(clockwise=clockwise)
    omega = (-1.0 if clockwise else 1.0) * SPEED / RADIUS
    for t in (2.0, 3.0, 8.5, 20.0, 29.0):
        angle = omega * (t - RAMP / 2)
        expected = (CENTER[0] + RADIUS * math.cos(angle), CENTER[1] + RADIUS * math.sin(angle), ALTITUDE)
        assert c.at(t).position == pytest.approx(expected, abs=1e-12), t
    assert c.period == pytest.approx(2 * math.pi * RADIUS / SPEED)
    assert c.first_lap_end == pytest.approx(2 * math.pi * RADIUS / SPEED + RAMP / 2)
    # At the end of the first lap the phase has gone round once: back at the start point.
    assert c.at(c.first_lap_end).position == pytest.approx(c.at(0.0).position, abs=1e-12)


def test_after_the_ramp_the_acceleration_is_centripetal() -> None:
    c = make_circle()
    for t in (2.0, 4.0, 11.1, 25.0):
        p, a = arr(c.at(t).position), arr(c.at(t).acceleration)
        inward = arr((CENTER[0], CENTER[1], ALTITUDE)) - p
        assert np.linalg.norm(a) == pytest.approx(SPEED**2 / RADIUS, rel=1e-12)
        np.testing.assert_allclose(a / np.linalg.norm(a), inward / np.linalg.norm(inward), atol=1e-12)
        assert float(np.dot(a, arr(c.at(t).velocity))) == pytest.approx(0.0, abs=1e-12)  # no speed change


def finite_difference_check(reference: object, times: list[float], h: float = 1e-5) -> None:
    """Each derivative (velocity .. snap) is the central difference of the order below."""
    for t in times:
        d = [arr(v) for v in reference.derivatives(t, 4)]  # type: ignore[attr-defined]
        for k in range(1, 5):
            lo = arr(reference.derivatives(t - h, k - 1)[k - 1])  # type: ignore[attr-defined]
            hi = arr(reference.derivatives(t + h, k - 1)[k - 1])  # type: ignore[attr-defined]
            np.testing.assert_allclose((hi - lo) / (2 * h), d[k], rtol=1e-6, atol=1e-6, err_msg=f"t={t} order={k}")


@pytest.mark.parametrize("clockwise", [False, True])
def test_the_circle_s_derivatives_are_finite_differences(clockwise: bool) -> None:
    finite_difference_check(make_circle(clockwise=clockwise), [0.01, 0.4, 1.0, 1.9, RAMP + 1e-4, 2.3, 9.0])


def test_the_circle_s_snap_is_continuous_at_the_end_of_the_ramp() -> None:
    # The phase's 4th derivative, rate s'''(1) / ramp^3, is zero at the end of the ramp: no step in snap.
    c = make_circle()
    before, after = c.derivatives(RAMP - 1e-9, 4), c.derivatives(RAMP + 1e-9, 4)
    for k in range(5):
        np.testing.assert_allclose(before[k], after[k], atol=1e-6, err_msg=str(k))


def test_the_circle_holds_where_it_is_at_the_end_of_its_duration() -> None:
    c = make_circle(duration=9.0)
    end = c.at(9.0)
    # derivatives() holds it too: the same point, at rest (it once went on round the circle).
    assert c.derivatives(9.0, 4) == [end.position] + [(0.0, 0.0, 0.0)] * 4
    assert c.derivatives(20.0, 2) == [end.position] + [(0.0, 0.0, 0.0)] * 2
    assert end.position == pytest.approx(c.derivatives(8.999999999, 0)[0], abs=1e-8)
    assert (end.velocity, end.acceleration, end.yaw) == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.3)
    assert c.at(50.0) == end
    assert c.held_over(9.0) == (9.0, math.inf)
    assert c.held_over(100.0) == (9.0, math.inf)


# -- the figure eight ---------------------------------------------------------------------------


def test_the_figure_eight_starts_at_its_centre_at_rest_heading_to_plus_x_and_plus_y() -> None:
    e = make_eight()
    start = e.derivatives(0.0, 3)
    assert start[0] == (CENTER[0], CENTER[1], ALTITUDE)
    assert start[1:] == [(0.0, 0.0, 0.0)] * 3
    vx, vy, vz = e.at(0.05).velocity
    assert vx > 0.0 and vy > 0.0 and vz == 0.0
    assert vy / vx == pytest.approx(1.0, rel=1e-3)  # x = (w/2) sin, y = (w/4) sin 2: equal slopes at 0


def test_the_figure_eight_is_as_wide_as_given_and_half_as_deep() -> None:
    e = make_eight()
    ts = np.linspace(RAMP, RAMP + e.period, 4001)
    xy = np.array([e.at(t).position[:2] for t in ts])
    assert xy[:, 0].max() - xy[:, 0].min() == pytest.approx(3.0, rel=1e-6)
    assert xy[:, 1].max() - xy[:, 1].min() == pytest.approx(1.5, rel=1e-6)
    assert xy[:, 0].mean() == pytest.approx(CENTER[0], abs=1e-3)


def test_the_figure_eight_s_average_speed_over_a_lap_is_the_given_speed() -> None:
    e = make_eight()
    n = 20000
    h = e.period / n
    length = sum(np.linalg.norm(arr(e.at(RAMP + (i + 0.5) * h).velocity)) * h for i in range(n))
    assert length / e.period == pytest.approx(SPEED, rel=1e-6)
    # It closes: one period later it is where it was, moving the same way.
    for t in (RAMP, 5.0):
        assert e.at(t + e.period).position == pytest.approx(e.at(t).position, abs=1e-9)
        assert e.at(t + e.period).velocity == pytest.approx(e.at(t).velocity, abs=1e-9)


def test_the_figure_eight_crosses_its_centre_twice_a_lap() -> None:
    e = make_eight()
    for k in range(1, 5):  # the phase is k pi at ramp / 2 + k period / 2
        t = RAMP / 2 + k * e.period / 2
        assert e.at(t).position == pytest.approx((CENTER[0], CENTER[1], ALTITUDE), abs=1e-9), k
    # Between the crossings it is not at the centre.
    t = RAMP / 2 + e.period / 4
    assert math.dist(e.at(t).position[:2], CENTER) > 1.0


def test_the_figure_eight_s_derivatives_are_finite_differences() -> None:
    finite_difference_check(make_eight(), [0.01, 0.4, 1.3, 1.95, 2.0001, 3.0, 6.2, 11.0])


# -- waypoints as steps (RotorS) ----------------------------------------------------------------

WAYPOINTS = (
    Waypoint(2.0, (1.0, 1.0, 1.5), 0.0),
    Waypoint(8.0, (-1.0, 1.0, 1.5), math.pi / 2),
    Waypoint(3.0, (-1.0, -1.0, 2.0), math.pi),
)


def test_waypoint_i_holds_from_the_sum_of_the_earlier_waits() -> None:
    steps = WaypointSteps(WAYPOINTS)
    assert steps.duration == 13.0
    for t, i in ((0.0, 0), (1.999, 0), (2.0, 1), (9.999, 1), (10.0, 2), (12.9, 2), (13.0, 2), (1e6, 2), (-1.0, 0)):
        point = steps.at(t)
        assert (point.position, point.yaw) == (WAYPOINTS[i].position, WAYPOINTS[i].yaw), t
        assert (point.velocity, point.acceleration, point.yaw_rate) == ((0.0,) * 3, (0.0,) * 3, 0.0)
        assert steps.derivatives(t, 4) == [WAYPOINTS[i].position] + [(0.0, 0.0, 0.0)] * 4


def test_waypoint_steps_are_held_over_their_own_wait_and_the_last_forever() -> None:
    steps = WaypointSteps(WAYPOINTS)
    assert steps.held_over(0.0) == (0.0, 2.0)
    assert steps.held_over(1.5) == (0.0, 2.0)
    assert steps.held_over(2.0) == (2.0, 10.0)
    assert steps.held_over(10.0) == (10.0, math.inf)
    assert steps.held_over(500.0) == (10.0, math.inf)


def test_no_waypoints_is_refused() -> None:
    with pytest.raises(ControllerError, match="a waypoint list needs at least one waypoint"):
        WaypointSteps(())


# -- smoothed waypoints -------------------------------------------------------------------------


def test_smoothed_waypoints_hover_at_the_first_for_its_wait() -> None:
    s = smoothed(WAYPOINTS, 1.0)
    assert s.start == 2.0
    for t in (0.0, 1.0, 2.0):
        point = s.at(t)
        assert point.position == WAYPOINTS[0].position and point.yaw == 0.0
        assert (point.velocity, point.acceleration, point.yaw_rate) == ((0.0,) * 3, (0.0,) * 3, 0.0)
    assert s.held_over(0.5) == (0.0, 2.0)


def test_smoothed_waypoints_pass_through_every_waypoint_and_end_at_rest_at_the_last() -> None:
    s = smoothed(WAYPOINTS, 1.0)
    # The pieces last their straight length over the average speed; the inner waits do not count.
    lengths = [math.dist(a.position, b.position) for a, b in itertools.pairwise(WAYPOINTS)]
    assert s.path.times == pytest.approx((0.0, lengths[0], lengths[0] + lengths[1]))
    assert s.duration == pytest.approx(2.0 + sum(lengths) + 3.0)
    for i, tau in enumerate(s.path.times):
        point = s.at(s.start + tau)
        assert point.position == pytest.approx(WAYPOINTS[i].position, abs=1e-9), i
        assert math.remainder(point.yaw - WAYPOINTS[i].yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-12), i
    # Moving in between...
    middle = s.at(s.start + 0.5 * lengths[0])
    assert np.linalg.norm(arr(middle.velocity)) > 0.5
    assert s.held_over(s.start + 0.5 * lengths[0]) == (s.start + 0.5 * lengths[0],) * 2
    # ...and at rest at the last one, from the end of the path on.
    end = s.start + s.path.duration
    for t in (end, end + 1.0, s.duration, 1e4):
        point = s.at(t)
        assert point.position == pytest.approx(WAYPOINTS[-1].position, abs=1e-9)
        np.testing.assert_allclose([*point.velocity, *point.acceleration, point.yaw_rate], 0.0, atol=1e-9)
    assert s.held_over(end + 1.0) == (end, math.inf)


def test_smoothed_waypoints_turn_the_short_way_round_with_the_yaw_rate_of_the_yaw() -> None:
    wps = (Waypoint(1.0, (0.0, 0.0, 1.0), math.radians(170.0)), Waypoint(1.0, (2.0, 0.0, 1.0), math.radians(-170.0)))
    s = smoothed(wps, 1.0)
    yaws = [s.at(s.start + tau).yaw for tau in np.linspace(0.0, s.path.duration, 51)]
    # Through 180 deg (20 deg of turn), not back through 0 (340 deg).
    assert all(abs(y) >= math.radians(170.0) - 1e-9 for y in yaws)
    h = 1e-6
    for tau in (0.3, 1.0, 1.7):
        t = s.start + tau
        difference = math.remainder(s.at(t + h).yaw - s.at(t - h).yaw, 2 * math.pi) / (2 * h)
        assert s.at(t).yaw_rate == pytest.approx(difference, rel=1e-5)
        assert s.at(t).yaw_rate > 0.0


def test_smoothed_waypoints_derivatives_are_finite_differences() -> None:
    s = smoothed(WAYPOINTS, 1.0)
    finite_difference_check(s, [s.start + tau for tau in (0.2, 1.0, 2.83, 3.5, 4.0)])


def test_smoothing_needs_two_waypoints_and_distinct_neighbours() -> None:
    with pytest.raises(ControllerError, match="smoothing needs at least two waypoints"):
        smoothed(WAYPOINTS[:1], 1.0)
    with pytest.raises(ControllerError, match="two consecutive waypoints are the same point"):
        smoothed((WAYPOINTS[0], WAYPOINTS[0]), 1.0)
    with pytest.raises(ControllerError, match="average speed must be a finite number > 0 m/s"):
        smoothed(WAYPOINTS, 0.0)


# -- minimum snap through a scenario's waypoints ------------------------------------------------


def test_minimum_snap_follows_its_path_then_holds() -> None:
    path = minimum_snap([(0.0, 0.0, 1.0), (1.0, 1.0, 1.5), (2.0, 0.0, 1.0)], [1.5, 1.5])
    m = MinimumSnap(path, 0.4, 10.0)
    for t in (0.0, 0.7, 1.5, 2.9):
        point, d = m.at(t), path.derivatives(t)
        assert (point.position, point.velocity, point.acceleration, point.yaw) == (d[0], d[1], d[2], 0.4)
        assert m.held_over(t) == (t, t)
    assert m.at(3.0).position == pytest.approx((2.0, 0.0, 1.0), abs=1e-9)
    assert m.at(7.0) == m.at(5.0)
    assert m.held_over(5.0) == (3.0, math.inf)
    assert m.duration == 10.0


# -- what every reference promises --------------------------------------------------------------


def references() -> list[tuple[str, Reference]]:
    path = minimum_snap([(0.0, 0.0, 1.0), (1.0, 1.0, 1.5), (2.0, 0.0, 1.0)], [1.5, 1.5])
    return [
        ("circle", make_circle(duration=9.0)),
        ("figure8", make_eight()),
        ("steps", WaypointSteps(WAYPOINTS)),
        ("smoothed", smoothed(WAYPOINTS, 1.0)),
        ("min_snap", MinimumSnap(path, 0.4, 10.0)),
    ]


@pytest.mark.parametrize(("name", "reference"), references(), ids=[n for n, _ in references()])
def test_held_over_is_where_at_returns_the_same_point_and_moving_references_are_degenerate(
    name: str, reference: Reference
) -> None:
    for t in np.linspace(0.0, reference.duration + 5.0, 97):
        t = float(t)
        start, end = reference.held_over(t)
        assert start <= t and (start < end or start == end == t), (name, t)
        if start == end:  # moving: its velocity is not zero (or it is just about to move or stop)
            continue
        here = reference.at(t)
        assert here.velocity == (0.0, 0.0, 0.0) or max(map(abs, here.velocity)) < 1e-9
        for u in (start, 0.5 * (start + min(end, start + 100.0)), min(end, start + 100.0) - 1e-9):
            other = reference.at(u)
            assert other.position == pytest.approx(here.position, abs=1e-9), (name, t, u)
            assert other.yaw == pytest.approx(here.yaw), (name, t, u)
    moving = [float(t) for t in np.linspace(0.0, reference.duration, 97) if any(reference.at(float(t)).velocity)]
    for t in moving:
        if np.linalg.norm(arr(reference.at(t).velocity)) > 1e-6:
            assert reference.held_over(t) == (t, t), (name, t)


@pytest.mark.parametrize(("name", "reference"), references(), ids=[n for n, _ in references()])
def test_at_is_the_first_three_derivatives(name: str, reference: Reference) -> None:
    for t in np.linspace(0.0, reference.duration + 5.0, 61):
        point, d = reference.at(float(t)), reference.derivatives(float(t), 2)  # type: ignore[attr-defined]
        for got, want in zip((point.position, point.velocity, point.acceleration), d, strict=True):
            assert got == pytest.approx(want, abs=1e-9), (name, float(t))
