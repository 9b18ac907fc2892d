"""The physics engines by name: one place that knows them all, so the interface imports none."""

from __future__ import annotations

import enum
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from quad_sim.errors import SimConfigError

from .backend import PhysicsBackend
from .scenery import EMPTY, Scenery

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams


class BackendKind(enum.Enum):
    PYBULLET = "pybullet"
    REFERENCE = "reference"


def make_backend(
    kind: BackendKind | str,
    params: VehicleParams,
    *,
    dt: float,
    positions: Sequence[Sequence[float]] = ((0.0, 0.0, 1.0),),
    gui: bool = False,
    scenery: Scenery = EMPTY,
    prepare: Callable[[int], object] | None = None,
) -> PhysicsBackend:
    """A backend by kind with one body per position (m, world: where the bodies are loaded; the
    simulator's reset puts them where a run starts) in ``scenery``'s world; imports lazily so the
    reference backend needs no pybullet. ``prepare`` (pybullet only) runs on the client before any
    body but the ground is made (PyBulletBackend)."""
    try:
        kind = BackendKind(kind)
    except ValueError:
        allowed = ", ".join(k.value for k in BackendKind)
        raise SimConfigError(f"backend: unknown kind {kind!r} (allowed: {allowed})") from None
    if not (dt > 0.0 and np.isfinite(dt)):
        raise SimConfigError(f"dt must be a finite number > 0 s, got {dt}")
    if kind is BackendKind.PYBULLET:
        from .pybullet_backend import PyBulletBackend

        return PyBulletBackend(params, dt=dt, positions=positions, gui=gui, scenery=scenery, prepare=prepare)
    if gui:
        raise SimConfigError("gui: only the pybullet backend has a GUI (got gui=True with kind 'reference')")
    if not scenery.empty:
        # Its bodies fly over a flat ground: objects it cannot collide with would be a silent lie.
        raise SimConfigError(f"world: only the pybullet backend has scenery (got {scenery.name!r} with 'reference')")
    if prepare is not None:
        raise SimConfigError("prepare: only the pybullet backend has a client to prepare (got kind 'reference')")
    from .reference_backend import ReferenceBackend

    return ReferenceBackend(params, dt=dt, n=len(positions))
