"""Several vehicles in one PyBullet world: one client, one ground plane, one body per vehicle.

The per-body set-up and the load convention are those of PyBulletBackend, repeated here
rather than shared so that the single-vehicle backend stays exactly as validated. With one
vehicle this world and PyBulletBackend make the same Bullet calls in the same order, so
they agree bit for bit (the tests check it).

Bodies collide with each other and with the ground through Bullet's default collision
filter (every group, every mask). Only the body box has a collision shape: rotors of two
vehicles can pass through each other, their boxes cannot.
"""

from __future__ import annotations

import itertools
import tempfile
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from .errors import SimConfigError, SimError
from .state import RigidBodyState
from .urdf import write_urdf

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams

# Body-frame loads of one vehicle for one step: forces (k, 3) N at points (k, 3) m, torque (3,) N m.
BodyLoads = tuple[np.ndarray, np.ndarray, np.ndarray]


def _check_positions(params: VehicleParams, n: int, positions: Sequence[Sequence[float]]) -> np.ndarray:
    arr = np.array(positions, dtype=float)
    if arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
        raise SimConfigError(f"positions: expected {n} positions of three finite numbers (m), got {positions!r}")
    size = np.array(params.body_size, dtype=float)
    # Bodies are loaded level, so their boxes overlap exactly when they overlap on every axis.
    # Bullet would resolve an overlap with an arbitrary, violent push on the first step.
    for i, j in itertools.combinations(range(n), 2):
        if np.all(np.abs(arr[i] - arr[j]) < size):
            raise SimConfigError(
                f"positions: vehicles {i} and {j} overlap ({arr[i].tolist()} and {arr[j].tolist()}; "
                f"body boxes are {list(params.body_size)} m, centres must differ by at least that on one axis)"
            )
    return arr


class MultiBodyWorld:
    """n vehicles stepped together (semi-implicit Euler, fixed step, no sub-steps, no damping)."""

    def __init__(
        self,
        params: VehicleParams,
        n: int,
        *,
        dt: float,
        positions: Sequence[Sequence[float]],
        gui: bool = False,
    ) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SimConfigError(f"n: the number of vehicles must be an integer >= 1, got {n!r}")
        if not (dt > 0.0 and np.isfinite(dt)):
            raise SimConfigError(f"dt must be a finite number > 0 s, got {dt}")
        start = _check_positions(params, n, positions)
        self._dt = float(dt)
        self._client = p.connect(p.GUI if gui else p.DIRECT)
        if self._client < 0:
            raise SimError("pybullet: cannot connect a physics client (GUI needs a display)")
        cid = self._client
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(0.0, 0.0, -params.gravity, physicsClientId=cid)
        # numSubSteps=0: one stepSimulation is exactly one integration step of dt, for every body.
        p.setPhysicsEngineParameter(fixedTimeStep=self._dt, numSubSteps=0, physicsClientId=cid)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        self._plane = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=plane, physicsClientId=cid)
        bodies: list[int] = []
        with tempfile.TemporaryDirectory(prefix="quad_sim_urdf_") as tmp:
            urdf = str(write_urdf(params, tmp))
            for pos in start.tolist():
                # Without URDF_USE_INERTIA_FROM_FILE Bullet recomputes the inertia from the box.
                bodies.append(
                    p.loadURDF(urdf, basePosition=pos, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
                )
        for body in bodies:
            # The default 0.04 damping would act like an extra, unmodelled controller, and a body
            # asleep on the ground (or on another vehicle) would ignore its thrust.
            p.changeDynamics(
                body,
                -1,
                linearDamping=0.0,
                angularDamping=0.0,
                activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING,
                physicsClientId=cid,
            )
            info = p.getDynamicsInfo(body, -1, physicsClientId=cid)
            if not np.allclose(info[0], params.mass) or not np.allclose(info[2], params.inertia, rtol=1e-9):
                self.close()
                raise SimError(
                    f"pybullet: body {body} has mass {info[0]} and inertia {info[2]}, "
                    f"expected {params.mass}, {params.inertia}"
                )
        self._bodies = tuple(bodies)

    @property
    def n(self) -> int:
        return len(self._bodies)

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def client_id(self) -> int:
        return self._client

    @property
    def plane_id(self) -> int:
        return self._plane

    @property
    def body_ids(self) -> tuple[int, ...]:
        """Bullet body ids, in vehicle order."""
        return self._bodies

    def _check_count(self, items: Sequence[object], what: str) -> None:
        if len(items) != len(self._bodies):
            raise SimError(f"{what}: expected one per vehicle ({len(self._bodies)}), got {len(items)}")

    def reset(self, states: Sequence[RigidBodyState]) -> None:
        """Teleport every body to its state (position, orientation, world velocities)."""
        self._check_count(states, "reset states")
        cid = self._client
        for body, state in zip(self._bodies, states, strict=True):
            p.resetBasePositionAndOrientation(
                body, state.position.tolist(), state.orientation.tolist(), physicsClientId=cid
            )
            p.resetBaseVelocity(
                body, state.linear_velocity.tolist(), state.angular_velocity.tolist(), physicsClientId=cid
            )

    def step(self, loads: Sequence[BodyLoads]) -> None:
        """Apply each vehicle's body-frame loads, then advance every body by one dt together.

        As PhysicsBackend.step: forces at points, both in the body (centre-of-mass) frame, and a
        body-frame torque, acting for this step only.
        """
        self._check_count(loads, "loads")
        # Checked before any load is applied: a half-applied set would stay on the bodies
        # (Bullet clears loads only in stepSimulation) and leak into the next step.
        for i, (forces_body, points_body, torque_body) in enumerate(loads):
            k = len(forces_body)
            if np.shape(forces_body) != (k, 3) or np.shape(points_body) != (k, 3) or np.shape(torque_body) != (3,):
                raise SimError(
                    f"loads of vehicle {i}: expected forces (k, 3), points (k, 3), torque (3,), got shapes "
                    f"{np.shape(forces_body)}, {np.shape(points_body)}, {np.shape(torque_body)}"
                )
        cid = self._client
        for body, (forces_body, points_body, torque_body) in zip(self._bodies, loads, strict=True):
            # Bullet clears external loads after every stepSimulation, so they are applied each step.
            # LINK_FRAME on the base: force and point are both in the base (centre-of-mass) frame.
            for force, point in zip(forces_body.tolist(), points_body.tolist(), strict=True):
                p.applyExternalForce(body, -1, force, point, p.LINK_FRAME, physicsClientId=cid)
            p.applyExternalTorque(body, -1, torque_body.tolist(), p.LINK_FRAME, physicsClientId=cid)
        p.stepSimulation(physicsClientId=cid)

    def states(self) -> list[RigidBodyState]:
        """Every body's state at the end of the last step (angular velocity in the world frame)."""
        cid = self._client
        out = []
        for body in self._bodies:
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
            lin, ang = p.getBaseVelocity(body, physicsClientId=cid)  # both world frame
            out.append(RigidBodyState(pos, orn, lin, ang))
        return out

    def close(self) -> None:
        if self._client >= 0:
            p.disconnect(physicsClientId=self._client)
            self._client = -1
