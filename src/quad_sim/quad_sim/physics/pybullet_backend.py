"""PyBullet world: ground plane, one body per vehicle from a generated URDF, loads in the body frame.

Each instance owns its physics client (never the default global one), so several worlds can
coexist in one process, e.g. in tests. Bodies collide with each other and with the ground
through Bullet's default collision filter (every group, every mask). Only the body box has a
collision shape: rotors of two vehicles can pass through each other, their boxes cannot.
"""

from __future__ import annotations

import itertools
import tempfile
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from quad_sim.errors import SimConfigError, SimError
from quad_sim.state import RigidBodyState

from .backend import BodyLoads, ListLoads, RawState, check_body_loads, check_one_per_body
from .pybullet_scenery import add_scenery
from .scenery import EMPTY, Scenery
from .urdf import write_urdf

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams


def open_world(params: VehicleParams, *, dt: float, gui: bool) -> tuple[int, int]:
    """A physics client of its own with gravity, a fixed step and the ground plane: (client, plane)."""
    if not (dt > 0.0 and np.isfinite(dt)):
        raise SimConfigError(f"dt must be a finite number > 0 s, got {dt}")
    cid = p.connect(p.GUI if gui else p.DIRECT)
    if cid < 0:
        raise SimError("pybullet: cannot connect a physics client (GUI needs a display)")
    p.resetSimulation(physicsClientId=cid)
    p.setGravity(0.0, 0.0, -params.gravity, physicsClientId=cid)
    # numSubSteps=0: one stepSimulation is exactly one integration step of dt.
    p.setPhysicsEngineParameter(fixedTimeStep=float(dt), numSubSteps=0, physicsClientId=cid)
    shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
    plane = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, physicsClientId=cid)
    return cid, plane


def load_vehicles(cid: int, params: VehicleParams, positions: Sequence[Sequence[float]]) -> list[int]:
    """One body per position, from the generated URDF, with the settings the validation relies on."""
    bodies: list[int] = []
    with tempfile.TemporaryDirectory(prefix="quad_sim_urdf_") as tmp:
        urdf = str(write_urdf(params, tmp))
        for position in positions:
            # Without URDF_USE_INERTIA_FROM_FILE Bullet recomputes the inertia from the box.
            bodies.append(
                p.loadURDF(urdf, basePosition=list(position), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
            )
    for body in bodies:
        # Pitfall 1 (docs/design.md): the default 0.04 damping would act like an extra, unmodelled controller.
        # Sleeping is disabled so that a body resting on the ground still responds to thrust.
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
            raise SimError(
                f"pybullet: body {body} has mass {info[0]} and inertia {info[2]}, "
                f"expected {params.mass}, {params.inertia}"
            )
    return bodies


def reset_body(cid: int, body: int, state: RigidBodyState) -> None:
    p.resetBasePositionAndOrientation(body, state.position.tolist(), state.orientation.tolist(), physicsClientId=cid)
    p.resetBaseVelocity(body, state.linear_velocity.tolist(), state.angular_velocity.tolist(), physicsClientId=cid)


def apply_loads(cid: int, body: int, forces_body: np.ndarray, points_body: np.ndarray, torque_body: np.ndarray) -> None:
    """Loads for the next stepSimulation only: Bullet clears them after every step (docs/design.md pitfall 2).

    LINK_FRAME on the base: force and point are both in the base (centre-of-mass) frame. The
    client id goes by position (it is the last parameter of each call): parsing the keyword
    costs more than the call itself does here, five times per body and physics step.
    """
    apply_force, frame = p.applyExternalForce, p.LINK_FRAME
    for force, point in zip(forces_body.tolist(), points_body.tolist(), strict=True):
        apply_force(body, -1, force, point, frame, cid)
    p.applyExternalTorque(body, -1, torque_body.tolist(), frame, cid)


def body_state(cid: int, body: int) -> RigidBodyState:
    pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
    lin, ang = p.getBaseVelocity(body, physicsClientId=cid)  # both world frame (docs/design.md pitfall 3)
    return RigidBodyState(pos, orn, lin, ang)


def check_positions(params: VehicleParams, positions: Sequence[Sequence[float]]) -> list[list[float]]:
    """Finite, non-overlapping start positions (m), one per body; SimConfigError otherwise."""
    arr = np.array(positions, dtype=float)
    n = len(arr)
    if n < 1 or arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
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
    return arr.tolist()


class PyBulletBackend:
    """PhysicsBackend on PyBullet (semi-implicit Euler, fixed step, no sub-steps, no damping).

    positions: where the bodies are loaded, one per vehicle (m, world; default one body at
    (0, 0, 1)); reset() puts them where a run starts. With one body, n vehicles' worlds and
    this one make the same Bullet calls in the same order, so they agree bit for bit.
    scenery: the static world (config/worlds/), added before the vehicles (a renderer loaded
    later draws only bodies made after it, sensors/pybullet_camera.py); the empty world adds
    nothing, so the default world is the one this backend always had.
    prepare: called with the client once the ground plane exists and before any other body is
    made: where a renderer plugin that draws only later bodies is loaded (the camera's EGL).
    """

    def __init__(
        self,
        params: VehicleParams,
        *,
        dt: float,
        positions: Sequence[Sequence[float]] = ((0.0, 0.0, 1.0),),
        gui: bool = False,
        scenery: Scenery = EMPTY,
        prepare: Callable[[int], object] | None = None,
    ) -> None:
        start = check_positions(params, positions)
        self._client, self._plane = open_world(params, dt=dt, gui=gui)
        self._dt = float(dt)
        try:
            if prepare is not None:
                prepare(self._client)
            self._scenery = tuple(add_scenery(self._client, scenery))
            # The objects' bodies (the ground, when there is one, comes first and is not an object).
            objects = self._scenery[len(self._scenery) - len(scenery.objects) :]
            self._objects = {body: k for k, body in enumerate(objects)}
            self._bodies = tuple(load_vehicles(self._client, params, start))
        except BaseException:
            self.close()
            raise

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def n(self) -> int:
        return len(self._bodies)

    @property
    def client_id(self) -> int:
        return self._client

    @property
    def plane_id(self) -> int:
        return self._plane

    @property
    def scenery_ids(self) -> tuple[int, ...]:
        """Bullet body ids of the world file's ground and objects, in file order (none: empty world)."""
        return self._scenery

    @property
    def body_ids(self) -> tuple[int, ...]:
        """Bullet body ids, in vehicle order."""
        return self._bodies

    def reset(self, states: Sequence[RigidBodyState]) -> None:
        check_one_per_body(len(self._bodies), states, "reset states")
        for body, state in zip(self._bodies, states, strict=True):
            reset_body(self._client, body, state)

    def step(self, loads: Sequence[BodyLoads]) -> None:
        check_body_loads(len(self._bodies), loads)
        for body, (forces_body, points_body, torque_body) in zip(self._bodies, loads, strict=True):
            apply_loads(self._client, body, forces_body, points_body, torque_body)
        p.stepSimulation(physicsClientId=self._client)

    def states(self) -> list[RigidBodyState]:
        return [body_state(self._client, body) for body in self._bodies]

    def step_lists(self, loads: Sequence[ListLoads]) -> list[RawState]:
        """step() for loads as plain lists, returning every body's state as Bullet's tuples.

        The same Bullet calls as step() then states(), without the array round trips or the
        checks: for callers that build the loads themselves (the simulator, from RotorLoads).
        """
        # apply_loads, stepSimulation and states without the records, inlined: once per physics step.
        cid, frame, apply_force, apply_torque = self._client, p.LINK_FRAME, p.applyExternalForce, p.applyExternalTorque
        for body, (forces, points, torque) in zip(self._bodies, loads, strict=True):
            for force, point in zip(forces, points, strict=True):
                apply_force(body, -1, force, point, frame, cid)
            apply_torque(body, -1, torque, frame, cid)
        p.stepSimulation(cid)
        pose, velocity = p.getBasePositionAndOrientation, p.getBaseVelocity
        return [(*pose(body, cid), *velocity(body, cid)) for body in self._bodies]

    def contacts(self) -> list[tuple[int, int]]:
        """Pairs (i, j), i < j, of vehicles whose bodies touch: getContactPoints has a point between
        the two bodies. Those are the contacts the last stepSimulation found (after reset(), still
        the ones before it): one query of the whole world, filtered, not one per pair."""
        index = {body: i for i, body in enumerate(self._bodies)}
        pairs = set()
        for point in p.getContactPoints(physicsClientId=self._client):
            i, j = index.get(point[1]), index.get(point[2])
            if i is not None and j is not None and i != j:
                pairs.add((min(i, j), max(i, j)))
        return sorted(pairs)

    def scenery_contacts(self) -> list[tuple[int, int]]:
        """Pairs (vehicle i, object k) whose bodies touch, from the same one query as contacts()."""
        if not self._objects:
            return []
        index = {body: i for i, body in enumerate(self._bodies)}
        pairs = set()
        for point in p.getContactPoints(physicsClientId=self._client):
            a, b = point[1], point[2]
            if a in index and b in self._objects:
                pairs.add((index[a], self._objects[b]))
            elif b in index and a in self._objects:
                pairs.add((index[b], self._objects[a]))
        return sorted(pairs)

    def close(self) -> None:
        if self._client >= 0:
            p.disconnect(physicsClientId=self._client)
            self._client = -1
