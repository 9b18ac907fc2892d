"""The closed-form minimum-snap spline (min_snap.py): its constraints, its smoothness, and that it is the minimum.

The polynomials are evaluated here with numpy.polynomial, not with PolynomialPath.derivatives,
so the path's own evaluation is checked against an independent one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import polynomial as P

from quad_controller.errors import ControllerError
from quad_controller.min_snap import COEFFS, PolynomialPath, minimum_snap, segment_times, snap_cost

POINTS = [(0.0, 0.0, 1.0), (1.0, 0.5, 1.5), (2.5, -0.5, 1.2), (1.0, -2.0, 2.0), (0.0, 0.0, 1.0)]
DURATIONS = [1.0, 2.5, 0.7, 3.0]  # pieces of very different lengths


@pytest.fixture(scope="module")
def path() -> PolynomialPath:
    return minimum_snap(POINTS, DURATIONS)


def piece_derivative(path: PolynomialPath, piece: int, r: int, s: float) -> np.ndarray:
    """d^r p / dtau^r of piece ``piece`` at normalised time s, from its coefficients by numpy."""
    T = path.times[piece + 1] - path.times[piece]
    c = path.coefficients[piece]  # (8, 3), lowest power first, in s
    return (
        np.array([P.polyval(s, P.polyder(c[:, axis], r)) if r else P.polyval(s, c[:, axis]) for axis in range(3)])
        / T**r
    )


def test_the_times_are_the_running_sums_of_the_durations(path: PolynomialPath) -> None:
    assert path.times == pytest.approx((0.0, 1.0, 3.5, 4.2, 7.2))
    assert path.duration == pytest.approx(7.2)
    assert path.coefficients.shape == (4, COEFFS, 3)


def test_it_passes_through_every_waypoint_at_its_time(path: PolynomialPath) -> None:
    for i, (t, point) in enumerate(zip(path.times, POINTS, strict=True)):
        assert path.derivatives(t, 0)[0] == pytest.approx(point, abs=1e-9), i
        # From both sides: the end of piece i - 1 and the start of piece i.
        if i > 0:
            np.testing.assert_allclose(piece_derivative(path, i - 1, 0, 1.0), point, atol=1e-9)
        if i < len(DURATIONS):
            np.testing.assert_allclose(piece_derivative(path, i, 0, 0.0), point, atol=1e-9)


def test_it_is_at_rest_at_both_ends(path: PolynomialPath) -> None:
    for t in (0.0, path.duration):
        d = path.derivatives(t, 3)
        for order in (1, 2, 3):  # velocity, acceleration, jerk
            assert d[order] == pytest.approx((0.0, 0.0, 0.0), abs=1e-9), (t, order)
    # Snap is free at the ends (the optimum does not pin it), and here it is not zero.
    assert max(abs(v) for v in path.derivatives(0.0, 4)[4]) > 1e-3


def test_derivatives_one_to_six_are_continuous_at_the_inner_waypoints(path: PolynomialPath) -> None:
    for i in range(1, len(DURATIONS)):
        for r in range(1, 7):
            left, right = piece_derivative(path, i - 1, r, 1.0), piece_derivative(path, i, r, 0.0)
            scale = max(1.0, float(np.max(np.abs(left))))
            np.testing.assert_allclose(left, right, atol=1e-7 * scale, err_msg=f"waypoint {i}, derivative {r}")
    # Not one polynomial in disguise: the 7th derivative does jump (C6, not C-infinity).
    jumps = [
        float(np.max(np.abs(piece_derivative(path, i - 1, 7, 1.0) - piece_derivative(path, i, 7, 0.0))))
        for i in range(1, len(DURATIONS))
    ]
    assert max(jumps) > 1e-2


def test_derivatives_agree_with_the_path_s_own_polynomials(path: PolynomialPath) -> None:
    for t in (0.3, 1.0, 2.2, 3.9, 6.0):
        i = max(k for k in range(len(DURATIONS)) if path.times[k] <= t)
        s = (t - path.times[i]) / (path.times[i + 1] - path.times[i])
        d = path.derivatives(t, 4)
        for r in range(5):
            np.testing.assert_allclose(d[r], piece_derivative(path, i, r, s), rtol=1e-9, atol=1e-9)


def test_derivatives_agree_with_finite_differences(path: PolynomialPath) -> None:
    h = 1e-4
    for t in (0.4, 1.7, 3.6, 5.5, 7.0):
        d = [np.array(v) for v in path.derivatives(t, 4)]
        pos = [np.array(path.derivatives(t + k * h, 0)[0]) for k in (-1, 0, 1)]
        np.testing.assert_allclose((pos[2] - pos[0]) / (2 * h), d[1], atol=1e-6)
        np.testing.assert_allclose((pos[2] - 2 * pos[1] + pos[0]) / h**2, d[2], atol=1e-4)
        # Jerk and snap from the differences of the order below (from positions alone they drown in rounding).
        for r in (3, 4):
            lo, hi = (np.array(path.derivatives(t + k * h, r - 1)[r - 1]) for k in (-1, 1))
            np.testing.assert_allclose((hi - lo) / (2 * h), d[r], rtol=1e-5, atol=1e-5)


def test_outside_its_time_the_path_holds_its_end_points(path: PolynomialPath) -> None:
    assert path.derivatives(-1.0, 2) == [POINTS[0], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
    after = path.derivatives(path.duration + 5.0, 4)
    assert after[0] == pytest.approx(POINTS[-1], abs=1e-9)
    assert after[1:] == [(0.0, 0.0, 0.0)] * 4


def test_one_piece_is_the_degree_7_smoothstep() -> None:
    """Rest to rest in one piece, the minimum snap is p0 + (p1 - p0)(35 s^4 - 84 s^5 + 70 s^6 - 20 s^7)."""
    p0, p1, T = np.array([1.0, -2.0, 0.5]), np.array([3.0, 1.0, 2.5]), 2.0
    path = minimum_snap([p0, p1], [T])
    smoothstep = np.array([0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0])
    expected = p0[None, :] * np.eye(COEFFS)[0][:, None] + smoothstep[:, None] * (p1 - p0)[None, :]
    np.testing.assert_allclose(path.coefficients[0], expected, atol=1e-9)
    # Its cost in closed form: |p1 - p0|^2 / T^7 times the integral of the smoothstep's 4th derivative squared.
    s4 = P.polyder(smoothstep, 4)
    integral = P.polyval(1.0, P.polyint(P.polymul(s4, s4)))
    exact = float(np.sum((p1 - p0) ** 2)) / T**7 * integral
    assert snap_cost(path) == pytest.approx(exact, rel=2e-4)  # the midpoint rule's error, h^2 / 24 f''
    assert snap_cost(path, samples_per_piece=4000) == pytest.approx(exact, rel=2e-6)


def admissible_directions(times: tuple[float, ...], rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """Random piecewise degree-7 perturbations that keep every constraint a competitor must meet.

    A competitor passes through the same waypoints at the same times, is at rest at both ends
    (velocity, acceleration and jerk zero) and has a square-integrable snap, so it is C3 at the
    inner waypoints (not C6: that the optimum is C6 is the claim under test). These are the
    perturbations h with h = 0 at every waypoint, h' = h'' = h''' = 0 at both ends and h C3.
    """
    durations = np.diff(times)
    n = len(durations)
    rows = []

    def row(piece: int, r: int, s: float) -> np.ndarray:
        out = np.zeros(COEFFS * n)
        for k in range(r, COEFFS):
            out[piece * COEFFS + k] = math.factorial(k) / math.factorial(k - r) * s ** (k - r)
        return out / durations[piece] ** r

    for i in range(n):
        rows += [row(i, 0, 0.0), row(i, 0, 1.0)]
    for r in (1, 2, 3):
        rows += [row(0, r, 0.0), row(n - 1, r, 1.0)]
    for i in range(n - 1):
        rows += [row(i, r, 1.0) - row(i + 1, r, 0.0) for r in (1, 2, 3)]
    A = np.array(rows)
    _, sv, vt = np.linalg.svd(A)
    null = vt[int(np.sum(sv > 1e-9 * sv[0])) :]
    assert null.shape[0] == 3 * n - 3  # 8n coefficients, 5n + 3 independent constraints
    out = []
    for _ in range(count):
        h = (rng.standard_normal((3, null.shape[0])) @ null).T.reshape(n, COEFFS, 3)
        np.testing.assert_allclose(A @ h.reshape(n * COEFFS, 3), 0.0, atol=1e-9)
        out.append(h)
    return out


def snap_inner_product(a: PolynomialPath, b: PolynomialPath) -> float:
    """The integral of snap_a . snap_b, exact: each snap is a cubic per piece, so 4-point Gauss-Legendre is exact."""
    nodes, weights = np.polynomial.legendre.leggauss(4)
    total = 0.0
    for i in range(len(a.times) - 1):
        t0, t1 = a.times[i], a.times[i + 1]
        for x, w in zip(nodes, weights, strict=True):
            t = t0 + (x + 1.0) / 2.0 * (t1 - t0)
            total += w * (t1 - t0) / 2.0 * float(np.dot(a.derivatives(t, 4)[4], b.derivatives(t, 4)[4]))
    return total


def test_it_is_the_minimum_every_admissible_perturbation_raises_the_snap_cost(path: PolynomialPath) -> None:
    rng = np.random.default_rng(7)
    best = snap_cost(path, samples_per_piece=100)
    assert snap_inner_product(path, path) == pytest.approx(snap_cost(path), rel=2e-4)
    for h in admissible_directions(path.times, rng, 6):
        perturbation = PolynomialPath(path.times, h)
        # Stationary: no first-order term, the snap of the path is orthogonal to every admissible one.
        cross = snap_inner_product(path, perturbation)
        assert abs(cross) < 1e-9 * math.sqrt(
            snap_inner_product(path, path) * snap_inner_product(perturbation, perturbation)
        )
        # A step that raises the cost by about 1 %, both ways.
        eps = 0.1 * math.sqrt(best / snap_cost(perturbation, samples_per_piece=100))
        for sign in (1.0, -1.0):
            moved = PolynomialPath(path.times, path.coefficients + sign * eps * h)
            # It still meets the constraints...
            for t, point in zip(path.times, POINTS, strict=True):
                assert moved.derivatives(t, 0)[0] == pytest.approx(point, abs=1e-9)
            for t in (0.0, path.duration):
                np.testing.assert_allclose(moved.derivatives(t, 3)[1:], 0.0, atol=1e-9)
            # ...and costs more.
            assert snap_cost(moved, samples_per_piece=100) > 1.009 * best, sign


def test_a_path_that_is_only_c4_costs_more(path: PolynomialPath) -> None:
    """The same constraints solved with continuity to the 4th derivative and the 5th and 6th pinned to zero instead."""
    n = len(DURATIONS)
    size = COEFFS * n

    def row(piece: int, r: int, s: float) -> np.ndarray:
        out = np.zeros(size)
        for k in range(r, COEFFS):
            out[piece * COEFFS + k] = math.factorial(k) / math.factorial(k - r) * s ** (k - r)
        return out / DURATIONS[piece] ** r

    rows, rhs = [], []
    for i in range(n):
        rows += [row(i, 0, 0.0), row(i, 0, 1.0)]
        rhs += [POINTS[i], POINTS[i + 1]]
    for r in (1, 2, 3):
        rows += [row(0, r, 0.0), row(n - 1, r, 1.0)]
        rhs += [(0.0, 0.0, 0.0)] * 2
    for i in range(n - 1):
        for r in (1, 2, 3, 4):
            rows.append(row(i, r, 1.0) - row(i + 1, r, 0.0))
            rhs.append((0.0, 0.0, 0.0))
        for r in (5, 6):
            rows.append(row(i + 1, r, 0.0))
            rhs.append((0.0, 0.0, 0.0))
    coefficients = np.linalg.solve(np.array(rows), np.array(rhs)).reshape(n, COEFFS, 3)
    other = PolynomialPath(path.times, coefficients)
    assert other.derivatives(path.times[2], 0)[0] == pytest.approx(POINTS[2], abs=1e-9)
    assert snap_cost(other) > 1.01 * snap_cost(path)


def test_segment_times_are_the_straight_lengths_over_the_speed() -> None:
    assert segment_times([(0, 0, 0), (3, 4, 0), (3, 4, 1)], 2.0) == pytest.approx([2.5, 0.5])


@pytest.mark.parametrize("speed", [0.0, -1.0, math.nan, math.inf])
def test_segment_times_refuse_a_bad_speed(speed: float) -> None:
    with pytest.raises(ControllerError, match=r"average speed must be a finite number > 0 m/s, got"):
        segment_times([(0, 0, 0), (1, 0, 0)], speed)


def test_segment_times_refuse_two_consecutive_equal_waypoints() -> None:
    with pytest.raises(
        ControllerError, match=r"two consecutive waypoints are the same point \(1\.0, 2\.0, 3\.0\): nothing to fly"
    ):
        segment_times([(0.0, 0.0, 0.0), (1.0, 2.0, 3.0), (1.0, 2.0, 3.0)], 1.0)


@pytest.mark.parametrize("points", [[], [(0.0, 0.0, 1.0)]])
def test_fewer_than_two_points_are_refused(points: list) -> None:
    with pytest.raises(ControllerError, match="a minimum-snap path needs at least two waypoints"):
        minimum_snap(points, [])


def test_the_durations_must_match_the_pieces() -> None:
    with pytest.raises(ControllerError, match=r"2 pieces need 2 durations, got 1"):
        minimum_snap([(0, 0, 0), (1, 0, 0), (2, 0, 0)], [1.0])


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_bad_durations_are_refused(bad: float) -> None:
    with pytest.raises(ControllerError, match=r"piece durations must be finite and > 0 s, got \[1\.0, "):
        minimum_snap([(0, 0, 0), (1, 0, 0), (2, 0, 0)], [1.0, bad])
