"""PyBullet world: ground plane, the vehicle from a generated URDF, loads applied in the body frame.

Each instance owns its physics client (never the default global one), so several worlds can
coexist in one process, e.g. in tests.
"""

from __future__ import annotations

import tempfile
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from .errors import SimConfigError, SimError
from .state import RigidBodyState
from .urdf import write_urdf

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams


class PyBulletBackend:
    """PhysicsBackend on PyBullet (semi-implicit Euler, fixed step, no sub-steps, no damping)."""

    def __init__(self, params: VehicleParams, *, dt: float, gui: bool = False) -> None:
        if not (dt > 0.0 and np.isfinite(dt)):
            raise SimConfigError(f"dt must be a finite number > 0 s, got {dt}")
        self._dt = float(dt)
        self._client = p.connect(p.GUI if gui else p.DIRECT)
        if self._client < 0:
            raise SimError("pybullet: cannot connect a physics client (GUI needs a display)")
        cid = self._client
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(0.0, 0.0, -params.gravity, physicsClientId=cid)
        # numSubSteps=0: one stepSimulation is exactly one integration step of dt.
        p.setPhysicsEngineParameter(fixedTimeStep=self._dt, numSubSteps=0, physicsClientId=cid)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        self._plane = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=plane, physicsClientId=cid)
        with tempfile.TemporaryDirectory(prefix="quad_sim_urdf_") as tmp:
            urdf = write_urdf(params, tmp)
            # Without URDF_USE_INERTIA_FROM_FILE Bullet recomputes the inertia from the box.
            self._body = p.loadURDF(
                str(urdf), basePosition=(0.0, 0.0, 1.0), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid
            )
        # Pitfall 1: the default 0.04 damping would act like an extra, unmodelled controller.
        # Sleeping is disabled so that a body resting on the ground still responds to thrust.
        p.changeDynamics(
            self._body,
            -1,
            linearDamping=0.0,
            angularDamping=0.0,
            activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING,
            physicsClientId=cid,
        )
        info = p.getDynamicsInfo(self._body, -1, physicsClientId=cid)
        if not np.allclose(info[0], params.mass) or not np.allclose(info[2], params.inertia, rtol=1e-9):
            raise SimError(
                f"pybullet: body has mass {info[0]} and inertia {info[2]}, expected {params.mass}, {params.inertia}"
            )

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def client_id(self) -> int:
        return self._client

    @property
    def body_id(self) -> int:
        return self._body

    def reset(self, state: RigidBodyState) -> None:
        cid = self._client
        p.resetBasePositionAndOrientation(
            self._body, state.position.tolist(), state.orientation.tolist(), physicsClientId=cid
        )
        p.resetBaseVelocity(
            self._body, state.linear_velocity.tolist(), state.angular_velocity.tolist(), physicsClientId=cid
        )

    def step(self, forces_body: np.ndarray, points_body: np.ndarray, torque_body: np.ndarray) -> None:
        cid = self._client
        body = self._body
        # Pitfall 2: Bullet clears external loads after every stepSimulation, so apply them each step.
        # LINK_FRAME on the base: force and point are both in the base (centre-of-mass) frame.
        for force, point in zip(forces_body.tolist(), points_body.tolist(), strict=True):
            p.applyExternalForce(body, -1, force, point, p.LINK_FRAME, physicsClientId=cid)
        p.applyExternalTorque(body, -1, torque_body.tolist(), p.LINK_FRAME, physicsClientId=cid)
        p.stepSimulation(physicsClientId=cid)

    def state(self) -> RigidBodyState:
        cid = self._client
        pos, orn = p.getBasePositionAndOrientation(self._body, physicsClientId=cid)
        lin, ang = p.getBaseVelocity(self._body, physicsClientId=cid)  # both world frame (pitfall 3)
        return RigidBodyState(pos, orn, lin, ang)

    def close(self) -> None:
        if self._client >= 0:
            p.disconnect(physicsClientId=self._client)
            self._client = -1
