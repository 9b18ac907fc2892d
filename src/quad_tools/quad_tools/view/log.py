"""The recording a flight is drawn into: what the live view and the replay both write through.

Every number waits in a batch and goes out as columns (rr.send_columns) once per BATCH_STEPS
control steps: one call per plotted series and batch instead of one rr.log per message, which
costs about 0.2 ms whatever it carries. The pose is kept at POSE_PERIOD of sim time only, and the
trail and the reference path are redrawn once per batch. Camera frames go through FrameWorker.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.world.description import description_urdf

from .frames import Frame, FrameWorker
from .layout import blueprint
from .scene import (
    ATTITUDE,
    BATCH_STEPS,
    DEPTH_PERIOD,
    IMAGE_PERIOD,
    POSE_PERIOD,
    ROTORS,
    TIMELINE,
    Decimator,
    Paths,
    Series,
    Trail,
    degrees_of,
    finite_rows,
    paths_of,
    setpoint_columns,
)
from .shapes import Shape, urdf_shapes

TRAIL_COLOUR = (255, 200, 40)
REFERENCE_COLOUR = (80, 220, 120)
ACTUAL_COLOUR = (230, 90, 60)
SETPOINT_COLOUR = (90, 160, 255)
ROTOR_COLOURS = ((230, 60, 60), (60, 120, 230), (240, 160, 40), (60, 190, 110))


@dataclass
class Vehicle:
    """One vehicle's batches, and what was drawn of it so far."""

    paths: Paths
    altitude: Series = field(default_factory=lambda: Series(1))  # odom z, every step
    pose: Series = field(default_factory=lambda: Series(7))  # x y z qx qy qz qw, decimated
    estimate: Series = field(default_factory=lambda: Series(4))  # imu/data's quaternion
    setpoint: Series = field(default_factory=lambda: Series(5))  # z qx qy qz qw
    motors: Series = field(default_factory=lambda: Series(ROTORS))
    reference: Series = field(default_factory=lambda: Series(3))  # x y z, decimated
    trail: Trail = field(default_factory=Trail)
    reference_path: Trail = field(default_factory=Trail)
    pose_due: Decimator = field(default_factory=lambda: Decimator(POSE_PERIOD))
    reference_due: Decimator = field(default_factory=lambda: Decimator(POSE_PERIOD))
    image_due: Decimator = field(default_factory=lambda: Decimator(IMAGE_PERIOD))
    depth_due: Decimator = field(default_factory=lambda: Decimator(DEPTH_PERIOD))


def log_model(rec: rr.RecordingStream, path: str, shapes: Sequence[Shape]) -> None:
    """The vehicle's shapes, static, under ``path`` (in the body frame the pose moves)."""
    for s in shapes:
        where = f"{path}/{s.link}/{s.name}"
        colour = [s.rgba]
        if s.kind == "box":
            half = [v / 2 for v in s.size]
            rec.log(
                where,
                rr.Boxes3D(
                    half_sizes=[half], centers=[s.center], quaternions=[s.quaternion], colors=colour, fill_mode="solid"
                ),
                static=True,
            )
        elif s.kind == "cylinder":
            radius, length = s.size
            rec.log(
                where,
                rr.Cylinders3D(
                    lengths=[length],
                    radii=[radius],
                    centers=[s.center],
                    quaternions=[s.quaternion],
                    colors=colour,
                    fill_mode="solid",
                ),
                static=True,
            )
        else:
            rec.log(
                where, rr.Ellipsoids3D(half_sizes=[[s.size[0]] * 3], centers=[s.center], colors=colour), static=True
            )


class FlightLog:
    """Takes a flight's numbers by vehicle namespace and draws them into ``rec`` in batches.

    The ``on_*`` methods take plain numbers and stamps (ns) and do no more than append; ``step``
    counts control steps and sends the batches every ``batch_steps``. ``frame_wait``: a replay
    waits for the frame worker instead of dropping frames.
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        namespaces: Sequence[str],
        vehicle: VehicleParams,
        *,
        batch_steps: int = BATCH_STEPS,
        frame_wait: bool = False,
    ) -> None:
        if batch_steps < 1:
            raise ValueError(f"batch_steps must be at least 1, got {batch_steps}")
        self.rec = rec
        self.batch_steps = batch_steps
        self.vehicles = {ns: Vehicle(paths_of(ns)) for ns in namespaces}
        self._frame_wait = frame_wait
        self._steps = 0
        self._cameras: list[Paths] = []
        self._lock = threading.Lock()  # the blueprint is re-sent from the frame worker's thread
        self.frames = FrameWorker(rec, self._first_frame)
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)  # ENU, as the odom frame
        shapes = urdf_shapes(description_urdf(vehicle))
        for v in self.vehicles.values():
            self._log_styles(v.paths)
            log_model(rec, v.paths.model, shapes)
        self._send_blueprint()

    # -- what the messages carry (cheap: the flight's thread calls these) --------------------

    def on_odom(self, ns: str, stamp_ns: int, position: tuple[float, float, float], q: tuple[float, ...]) -> None:
        v = self.vehicles[ns]
        if v.altitude.add(stamp_ns, (position[2],)) and v.pose_due.due(stamp_ns):
            v.pose.add(stamp_ns, (*position, *q))

    def on_estimate(self, ns: str, stamp_ns: int, q: tuple[float, float, float, float]) -> None:
        self.vehicles[ns].estimate.add(stamp_ns, q)

    def on_setpoint(self, ns: str, stamp_ns: int, z: float, q: tuple[float, float, float, float]) -> None:
        self.vehicles[ns].setpoint.add(stamp_ns, (z, *q))

    def on_motors(self, ns: str, stamp_ns: int, speeds: Sequence[float]) -> None:
        if len(speeds) == ROTORS:
            self.vehicles[ns].motors.add(stamp_ns, tuple(speeds))

    def on_reference(self, ns: str, stamp_ns: int, position: tuple[float, float, float]) -> None:
        v = self.vehicles[ns]
        if v.reference_due.due(stamp_ns):
            v.reference.add(stamp_ns, position)

    def wants_frame(self, ns: str, stamp_ns: int, *, depth: bool) -> bool:
        """Whether a frame of this stamp is drawn (decimated): ask before building a Frame."""
        v = self.vehicles[ns]
        return (v.depth_due if depth else v.image_due).due(stamp_ns)

    def on_frame(self, ns: str, stamp_ns: int, width: int, height: int, *, depth: bool, data: object) -> None:
        paths = self.vehicles[ns].paths
        frame = Frame(paths.depth if depth else paths.image, stamp_ns, width, height, depth, data)
        self.frames.offer(frame, wait=self._frame_wait)

    def step(self) -> None:
        """One control step went by (a /clock): send the batches every ``batch_steps``."""
        self._steps += 1
        if self._steps >= self.batch_steps:
            self.flush()

    # -- sending -----------------------------------------------------------------------------

    def flush(self) -> None:
        """Send every batch now."""
        self._steps = 0
        for v in self.vehicles.values():
            self._send(v)

    def close(self) -> None:
        """Send what is left, and let the frame worker finish."""
        self.flush()
        self.frames.close()

    def _send(self, v: Vehicle) -> None:
        rec, p = self.rec, v.paths
        self._scalars(p.plot("altitude") + "/actual", *v.altitude.take())
        t, rows = v.estimate.take()
        if len(t):
            deg = degrees_of(rows)
            for i, name in enumerate(ATTITUDE):
                self._scalars(p.plot(name) + "/actual", t, deg[:, i])
        t, rows = v.setpoint.take()
        if len(t):
            sp = setpoint_columns(t, rows)
            self._scalars(p.plot("altitude") + "/setpoint", t, sp.altitude)
            for i, name in enumerate(ATTITUDE):
                self._scalars(p.plot(name) + "/setpoint", t, sp.attitude[:, i])
        t, rows = v.motors.take()
        if len(t):
            rec.send_columns(
                p.plot("motors"),
                indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                columns=rr.Scalars.columns(scalars=rows),
            )
        t, rows = v.pose.take()
        keep = finite_rows(rows)
        t, rows = t[keep], rows[keep]
        if len(t):
            rec.send_columns(
                p.body,
                indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                columns=rr.Transform3D.columns(translation=rows[:, :3], quaternion=rows[:, 3:7]),
            )
            v.trail.extend(rows[:, :3])
            rec.set_time(TIMELINE, duration=float(t[-1]))
            rec.log(p.trail, rr.LineStrips3D([v.trail.points], colors=[TRAIL_COLOUR], radii=[0.01]))
        t, rows = v.reference.take()
        rows = rows[finite_rows(rows)]
        if len(rows):
            v.reference_path.extend(rows)
            rec.set_time(TIMELINE, duration=float(t[-1]))
            rec.log(p.reference, rr.LineStrips3D([v.reference_path.points], colors=[REFERENCE_COLOUR], radii=[0.008]))

    def _scalars(self, path: str, t: np.ndarray, values: np.ndarray) -> None:
        if len(t):
            self.rec.send_columns(
                path, indexes=[rr.TimeColumn(TIMELINE, duration=t)], columns=rr.Scalars.columns(scalars=values.ravel())
            )

    def _log_styles(self, p: Paths) -> None:
        for quantity in ("altitude", *ATTITUDE):
            self.rec.log(
                p.plot(quantity) + "/actual", rr.SeriesLines(colors=[ACTUAL_COLOUR], names=[quantity]), static=True
            )
            self.rec.log(
                p.plot(quantity) + "/setpoint",
                rr.SeriesLines(colors=[SETPOINT_COLOUR], names=["setpoint"]),
                static=True,
            )
        names = [f"rotor {i}" for i in range(ROTORS)]
        self.rec.log(p.plot("motors"), rr.SeriesLines(colors=list(ROTOR_COLOURS), names=names), static=True)

    def _first_frame(self, path: str) -> None:
        with self._lock:
            for v in self.vehicles.values():
                if path in (v.paths.image, v.paths.depth) and v.paths not in self._cameras:
                    self._cameras.append(v.paths)
                    self._send_blueprint()

    def _send_blueprint(self) -> None:
        paths = [v.paths for v in self.vehicles.values()]
        self.rec.send_blueprint(blueprint(paths, self._cameras), make_active=True, make_default=True)
