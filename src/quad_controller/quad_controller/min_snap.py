"""Minimum-snap paths through waypoints (Mellinger and Kumar, ICRA 2011), in closed form.

Between consecutive waypoints each axis is a polynomial of degree 7. The path that minimises
the integral of the squared snap, passing through every waypoint at its time, at rest (zero
velocity, acceleration and jerk) at both ends, is the degree-7 spline whose derivatives 1 to 6
are continuous at the inner waypoints: the Euler-Lagrange equation of the integral makes each
piece a polynomial of degree 7, and the free inner derivatives make the natural conditions
continuity up to the 6th (as a cubic spline, the minimum of the squared acceleration, is C2).
Those are 8 conditions per piece, as many as its coefficients, so one linear solve gives the
optimum; no quadratic programme is needed. test_min_snap.py checks it against a perturbation.

Each piece is written in its normalised time s = tau / T_i in [0, 1], so the system stays well
conditioned for pieces of very different lengths.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ControllerError

DEGREE = 7
COEFFS = DEGREE + 1
# d^r/ds^r of s^k at s = 0 and s = 1, for r = 0..6: the rows of the constraint matrix.
_FACT = [math.factorial(k) for k in range(COEFFS)]


def _row(r: int, s: float, T: float) -> np.ndarray:
    """Coefficients of d^r p/dtau^r at normalised time s (0 or 1) of a piece of length T."""
    row = np.zeros(COEFFS)
    for k in range(r, COEFFS):
        falling = _FACT[k] / _FACT[k - r]
        row[k] = falling * (s ** (k - r) if k > r else 1.0)
    return row / T**r


@dataclass(frozen=True)
class PolynomialPath:
    """A piecewise polynomial path in three axes, piece i from times[i] to times[i + 1]."""

    times: tuple[float, ...]  # s, the start of each piece and the end of the last (len pieces + 1)
    coefficients: np.ndarray  # (pieces, 8, 3): in normalised time, lowest power first

    @property
    def duration(self) -> float:
        return self.times[-1]

    def derivatives(self, t: float, order: int = 2) -> list[tuple[float, float, float]]:
        """Position and its derivatives up to ``order`` (at most 4) at t (s); held before and after."""
        outside = t < 0.0 or t > self.times[-1]
        t = min(max(t, 0.0), self.times[-1])
        i = min(bisect.bisect_right(self.times, t) - 1, len(self.times) - 2)
        T = self.times[i + 1] - self.times[i]
        s = (t - self.times[i]) / T
        c = self.coefficients[i]
        out: list[tuple[float, float, float]] = []
        for r in range(order + 1):
            # Horner over the r-th derivative's coefficients, then the chain rule's 1/T^r.
            acc = np.zeros(3)
            for k in range(COEFFS - 1, r - 1, -1):
                acc = acc * s + c[k] * (_FACT[k] / _FACT[k - r])
            value = acc / T**r
            out.append((float(value[0]), float(value[1]), float(value[2])))
        if outside:  # the path holds its end points
            out = [out[0]] + [(0.0, 0.0, 0.0)] * order
        return out


def segment_times(points: Sequence[Sequence[float]], speed: float) -> list[float]:
    """Piece durations (s) from an average speed (m/s): each piece's straight length / speed."""
    if not (math.isfinite(speed) and speed > 0.0):
        raise ControllerError(f"average speed must be a finite number > 0 m/s, got {speed!r}")
    out = []
    for a, b in itertools.pairwise(points):
        length = math.dist(a, b)
        if length == 0.0:
            raise ControllerError(f"two consecutive waypoints are the same point {tuple(a)}: nothing to fly between")
        out.append(length / speed)
    return out


def minimum_snap(points: Sequence[Sequence[float]], durations: Sequence[float]) -> PolynomialPath:
    """The minimum-snap path through ``points`` (m, world), piece i lasting durations[i] s, at rest at both ends."""
    n = len(points) - 1
    if n < 1:
        raise ControllerError("a minimum-snap path needs at least two waypoints")
    if len(durations) != n:
        raise ControllerError(f"{n} pieces need {n} durations, got {len(durations)}")
    if not all(math.isfinite(T) and T > 0.0 for T in durations):
        raise ControllerError(f"piece durations must be finite and > 0 s, got {list(durations)}")
    size = COEFFS * n
    A = np.zeros((size, size))
    b = np.zeros((size, 3))
    row = 0

    def put(piece: int, coeffs: np.ndarray, rhs: Sequence[float] | None = None, sign: float = 1.0) -> None:
        A[row, piece * COEFFS : (piece + 1) * COEFFS] += sign * coeffs
        if rhs is not None:
            b[row] = rhs

    P = np.asarray(points, dtype=float)
    for i, T in enumerate(durations):
        put(i, _row(0, 0.0, T), P[i])
        row += 1
        put(i, _row(0, 1.0, T), P[i + 1])
        row += 1
    for r in (1, 2, 3):  # at rest at both ends
        put(0, _row(r, 0.0, durations[0]))
        row += 1
        put(n - 1, _row(r, 1.0, durations[-1]))
        row += 1
    for i in range(n - 1):  # derivatives 1..6 continuous at the inner waypoints
        for r in range(1, DEGREE):
            put(i, _row(r, 1.0, durations[i]))
            put(i + 1, _row(r, 0.0, durations[i + 1]), sign=-1.0)
            row += 1
    assert row == size
    coefficients = np.linalg.solve(A, b).reshape(n, COEFFS, 3)
    times = [0.0]
    for T in durations:
        times.append(times[-1] + T)
    return PolynomialPath(tuple(times), coefficients)


def snap_cost(path: PolynomialPath, *, samples_per_piece: int = 400) -> float:
    """The integral of |snap|^2 over the path (m^2/s^7), by the midpoint rule: for the tests."""
    total = 0.0
    for i in range(len(path.times) - 1):
        t0, t1 = path.times[i], path.times[i + 1]
        h = (t1 - t0) / samples_per_piece
        for k in range(samples_per_piece):
            snap = path.derivatives(t0 + (k + 0.5) * h, 4)[4]
            total += (snap[0] ** 2 + snap[1] ** 2 + snap[2] ** 2) * h
    return total
