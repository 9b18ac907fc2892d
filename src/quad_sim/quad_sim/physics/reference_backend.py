"""A numpy rigid body with the same integrator as Bullet: the test double and conformance reference.

Per step: translational and rotational velocities first (semi-implicit Euler, as Bullet),
then position and orientation from the new velocities. Rotation uses Euler's equations in
the body frame, including the gyroscopic term omega x (I omega), and the orientation is
advanced with the exponential map of the body rate (no Euler angles, docs/design.md pitfall 7).

The ground is crude: a plane at z = 0 the level box cannot sink below. If the centre drops
under the resting height (half the body height), it is put back there and any downward
velocity is zeroed. No friction, no tilt-dependent contact, no restitution: good enough for
"rests on the ground" and "takes off", not for landings. Bodies do not touch each other:
several vehicles fly through one another (contacts() is always empty).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from quad_sim.errors import SimConfigError
from quad_sim.state import RigidBodyState, quat_exp, quat_multiply, rotation_matrix

from .backend import BodyLoads, check_body_loads, check_one_per_body

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams


@dataclass
class _Body:
    x: np.ndarray  # position, world
    q: np.ndarray  # orientation (x, y, z, w), unit
    v: np.ndarray  # velocity, world
    w_body: np.ndarray  # body rate: Euler's equations are simple there (diagonal inertia)


class ReferenceBackend:
    """PhysicsBackend in numpy for n >= 1 bodies (see the module docstring for the integrator and the ground)."""

    def __init__(self, params: VehicleParams, *, dt: float, n: int = 1) -> None:
        if not (dt > 0.0 and np.isfinite(dt)):
            raise SimConfigError(f"dt must be a finite number > 0 s, got {dt}")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SimConfigError(f"n: the number of vehicles must be an integer >= 1, got {n!r}")
        self._dt = float(dt)
        self._mass = params.mass
        self._inertia = np.array(params.inertia, dtype=float)
        self._gravity = np.array([0.0, 0.0, -params.gravity])
        self._rest_height = 0.5 * params.body_size[2]
        self._bodies: list[_Body] = []
        self.reset([RigidBodyState.at_rest((0.0, 0.0, 1.0))] * n)

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def n(self) -> int:
        return len(self._bodies)

    def reset(self, states: Sequence[RigidBodyState]) -> None:
        if self._bodies:
            check_one_per_body(len(self._bodies), states, "reset states")
        self._bodies = [
            _Body(
                np.array(s.position),
                np.array(s.orientation),
                np.array(s.linear_velocity),
                rotation_matrix(np.array(s.orientation)).T @ np.asarray(s.angular_velocity),
            )
            for s in states
        ]

    def step(self, loads: Sequence[BodyLoads]) -> None:
        check_body_loads(len(self._bodies), loads)
        for body, (forces_body, points_body, torque_body) in zip(self._bodies, loads, strict=True):
            self._step_body(body, forces_body, points_body, torque_body)

    def _step_body(self, b: _Body, forces_body: np.ndarray, points_body: np.ndarray, torque_body: np.ndarray) -> None:
        dt = self._dt
        r = rotation_matrix(b.q)
        force_body = forces_body.sum(axis=0)
        torque = np.cross(points_body, forces_body).sum(axis=0) + torque_body
        # Velocities first ...
        b.v = b.v + (r @ force_body / self._mass + self._gravity) * dt
        w = b.w_body
        w_dot = (torque - np.cross(w, self._inertia * w)) / self._inertia
        b.w_body = w + w_dot * dt
        # ... then positions from the new velocities (semi-implicit Euler).
        b.x = b.x + b.v * dt
        q = quat_multiply(b.q, quat_exp(b.w_body * dt))  # body-frame increment on the right
        b.q = q / np.linalg.norm(q)
        if b.x[2] < self._rest_height:
            b.x[2] = self._rest_height
            if b.v[2] < 0.0:
                b.v[2] = 0.0

    def states(self) -> list[RigidBodyState]:
        return [RigidBodyState(b.x, b.q, b.v, rotation_matrix(b.q) @ b.w_body) for b in self._bodies]

    def contacts(self) -> list[tuple[int, int]]:
        return []  # the bodies pass through each other

    def scenery_contacts(self) -> list[tuple[int, int]]:
        return []  # it has no scenery (factory.make_backend refuses one)

    def close(self) -> None:
        pass
