"""The physics-engine interface the simulator drives (the engines by name: factory.make_backend).

One method set for any number of bodies, as crazyswarm2's simulator backends have: a
world of n >= 1 vehicles is reset, stepped and read as a whole, one vehicle being n = 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from quad_sim.errors import SimError
from quad_sim.state import RigidBodyState

# Body-frame loads of one body for one step: forces (k, 3) N at points (k, 3) m (relative to
# the centre of mass), torque (3,) N m.
BodyLoads = tuple[np.ndarray, np.ndarray, np.ndarray]
# The same as plain lists.
ListLoads = tuple[Sequence[Sequence[float]], Sequence[Sequence[float]], Sequence[float]]
# A state as the engine reports it: (position, orientation (x, y, z, w), linear velocity,
# angular velocity), world frame, plain floats; the quaternion is not normalised yet.
RawState = tuple[Sequence[float], Sequence[float], Sequence[float], Sequence[float]]


class PhysicsBackend(Protocol):
    """n rigid bodies (the vehicles) above a flat ground at z = 0, advanced together in fixed steps of dt."""

    @property
    def dt(self) -> float:
        """Physics step, s."""
        ...

    @property
    def n(self) -> int:
        """The number of bodies, >= 1."""
        ...

    def reset(self, states: Sequence[RigidBodyState]) -> None:
        """Teleport every body to its state (position, orientation, world velocities), one per body."""
        ...

    def step(self, loads: Sequence[BodyLoads]) -> None:
        """Advance every body one step of dt under gravity, contacts and its loads (one BodyLoads per body).

        The loads act for this step only: callers re-apply them every step (PyBullet clears them).
        """
        ...

    def states(self) -> list[RigidBodyState]:
        """Every body's state at the end of the last step (angular velocity in the world frame)."""
        ...

    def contacts(self) -> list[tuple[int, int]]:
        """Pairs (i, j), i < j, of bodies that touch after the last step."""
        ...

    def scenery_contacts(self) -> list[tuple[int, int]]:
        """Pairs (vehicle i, object k of the world file's objects) that touch after the last step."""
        ...

    def close(self) -> None:
        """Release the engine; further calls are undefined."""
        ...


class ListStepBackend(PhysicsBackend, Protocol):
    """A backend with a cheaper step for loads that are plain lists; the simulator uses it when present.

    step_lists(loads) must be step() then states() in effect, given the same loads as lists, and
    return each body's new state as a RawState: the numbers that states() would put in its
    RigidBodyState before normalising the quaternion.
    """

    def step_lists(self, loads: Sequence[ListLoads]) -> list[RawState]: ...


def check_one_per_body(n: int, items: Sequence[object], what: str) -> None:
    """SimError unless ``items`` has one entry per body: the backends' shared wording."""
    if len(items) != n:
        raise SimError(f"{what}: expected one per vehicle ({n}), got {len(items)}")


def check_body_loads(n: int, loads: Sequence[BodyLoads]) -> None:
    """One BodyLoads of consistent shapes per body, checked before any is applied: a half-applied
    set would stay on the bodies (Bullet clears loads only in stepSimulation) and leak into the next step."""
    check_one_per_body(n, loads, "loads")
    for i, (forces_body, points_body, torque_body) in enumerate(loads):
        k = len(forces_body)
        if np.shape(forces_body) != (k, 3) or np.shape(points_body) != (k, 3) or np.shape(torque_body) != (3,):
            raise SimError(
                f"loads of vehicle {i}: expected forces (k, 3), points (k, 3), torque (3,), got shapes "
                f"{np.shape(forces_body)}, {np.shape(points_body)}, {np.shape(torque_body)}"
            )
