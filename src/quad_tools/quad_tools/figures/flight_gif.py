"""An animated GIF of a flight, drawn from its ground-truth odometry (``quadsim render``).

This is the headless counterpart of PyBullet's GUI: it works on a machine without a display and
after the fact. Speed comes from drawing one small figure whose artists are created once and
only have their data replaced per frame (no new artists, no re-layout), and from sampling the
500 Hz odometry at the GIF's frame rate instead of drawing every step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Line3D, Poly3DCollection
from PIL import Image

from quad_tools.bag.bagdata import FlightData

from .gif import frame_ms, frame_times, palette_frame, save_gif

GIF = "flight.gif"
ARM = 0.17  # m, centre to rotor axis (Hummingbird, docs/design.md sec. 2)
DISC = 0.09  # m, rotor disc radius drawn: a little over half the arm, so neighbouring discs do not touch
WIDTH_PX, HEIGHT_PX, DPI = 480, 360, 100
MIN_SPAN = 1.0  # m: a hover still shows some room around the vehicle
# Rotor order of the topic contract: 0 front (+x), 1 left (+y), 2 rear (-x), 3 right (-y).
ROTOR_AXES = np.array([[ARM, 0, 0], [0, ARM, 0], [-ARM, 0, 0], [0, -ARM, 0]], dtype=float)
_CIRCLE = np.linspace(0.0, 2 * np.pi, 25)
DISC_RING = np.stack([DISC * np.cos(_CIRCLE), DISC * np.sin(_CIRCLE), np.zeros_like(_CIRCLE)], axis=1)


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """xyzw unit quaternion -> 3x3 matrix taking body (FLU) vectors to the world (ENU)."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def body_geometry(position: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World coordinates of (front arm (2,3), the other arms as a plus (5,3) path, 4 discs (4,25,3))."""
    rot = rotation_matrix(q)
    tips = position + ROTOR_AXES @ rot.T
    front = np.stack([position, tips[0]])
    # One polyline through the centre covers the left, rear and right arms without a gap.
    rest = np.stack([tips[1], tips[3], position, tips[2]])
    discs = position + (ROTOR_AXES[:, None, :] + DISC_RING[None, :, :]) @ rot.T
    return front, rest, discs


@dataclass
class Scene:
    """The figure and the artists that change per frame."""

    fig: Figure
    canvas: FigureCanvasAgg
    front: Line3D
    arms: Line3D
    discs: Poly3DCollection
    trail: Line3D
    shadow: Line3D
    drop: Line3D
    label: Text

    def frame(self, data: FlightData, idx: int) -> None:
        odom = data.odom
        pos = odom.position[idx]
        front, rest, discs = body_geometry(pos, odom.orientation[idx])
        self.front.set_data_3d(front[:, 0], front[:, 1], front[:, 2])
        self.arms.set_data_3d(rest[:, 0], rest[:, 1], rest[:, 2])
        self.discs.set_verts(list(discs))
        path = odom.position[: idx + 1]
        self.trail.set_data_3d(path[:, 0], path[:, 1], path[:, 2])
        self.shadow.set_data_3d(path[:, 0], path[:, 1], np.zeros(len(path)))
        self.drop.set_data_3d([pos[0], pos[0]], [pos[1], pos[1]], [0.0, pos[2]])
        roll, pitch, yaw = np.degrees(odom.euler[idx])
        self.label.set_text(
            f"t = {odom.t[idx]:5.2f} s   z = {pos[2]:.3f} m\n"
            f"roll {roll:+6.1f}  pitch {pitch:+6.1f}  yaw {yaw:+6.1f} deg"
        )

    def image(self) -> Image.Image:
        self.canvas.draw()
        rgba = np.asarray(self.canvas.buffer_rgba())
        return palette_frame(rgba[..., :3], colours=128)  # flat plot colours: 128 are plenty


def _limits(position: np.ndarray) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """Fixed axes for the whole flight (a moving camera would hide the motion), equal scale in x and y."""
    lo, hi = position.min(axis=0), position.max(axis=0)
    centre = (lo + hi) / 2
    z_top = max(float(hi[2]) + 2 * ARM, MIN_SPAN / 2)
    # A floor about as wide as the scene is tall keeps the box near a cube, which fills the frame.
    half = max(MIN_SPAN, float(np.max(hi[:2] - lo[:2])) + 2 * ARM, 0.8 * z_top) / 2
    return (
        (centre[0] - half, centre[0] + half),
        (centre[1] - half, centre[1] + half),
        (min(0.0, float(lo[2])), z_top),
    )


def build_scene(data: FlightData) -> Scene:
    fig = Figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    ax: Axes3D = fig.add_axes((0.0, 0.0, 1.0, 0.9), projection="3d")
    (xlim, ylim, zlim) = _limits(data.odom.position)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_zlim(*zlim)
    # Equal scale on all three axes, so attitude and climb look as they are; zoom trims the margins.
    ax.set_box_aspect((xlim[1] - xlim[0], ylim[1] - ylim[0], zlim[1] - zlim[0]), zoom=0.95)
    ax.set_xlabel("x (m)", labelpad=-6, fontsize=7)
    ax.set_ylabel("y (m)", labelpad=-6, fontsize=7)
    ax.set_zlabel("z (m)", labelpad=-6, fontsize=7)
    ax.tick_params(labelsize=6, pad=-2)
    ax.view_init(elev=20, azim=-60)
    # The ground: a grid of lines at z = 0, drawn once; the panes are turned off so it reads as a floor.
    for v in np.linspace(xlim[0], xlim[1], 9):
        ax.plot([v, v], ylim, [0, 0], color="0.75", lw=0.5)
    for v in np.linspace(ylim[0], ylim[1], 9):
        ax.plot(xlim, [v, v], [0, 0], color="0.75", lw=0.5)
    ax.grid(False)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_pane_color((1.0, 1.0, 1.0, 0.0))
    (trail,) = ax.plot([], [], [], color="tab:blue", lw=1.0, label="path")
    (shadow,) = ax.plot([], [], [], color="0.55", lw=0.8, ls="--", label="ground track")
    (drop,) = ax.plot([], [], [], color="0.55", lw=0.6, ls=":")
    (arms,) = ax.plot([], [], [], color="0.15", lw=2.2, solid_capstyle="round")
    (front,) = ax.plot([], [], [], color="tab:red", lw=2.6, solid_capstyle="round", label="front arm (rotor 0)")
    discs = Poly3DCollection([DISC_RING] * 4, facecolor=(0.3, 0.5, 0.9, 0.35), edgecolor="0.2", linewidths=0.6)
    ax.add_collection3d(discs)
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.93), fontsize=6, frameon=False)
    label = fig.text(0.02, 0.97, "", fontsize=7, family="monospace", va="top")
    fig.text(0.98, 0.97, data.path.name, fontsize=6, ha="right", va="top", color="0.4")
    return Scene(fig, canvas, front, arms, discs, trail, shadow, drop, label)


def render_gif(
    data: FlightData,
    path: Path,
    *,
    fps: float = 20.0,
    speed: float = 1.0,
    progress: Callable[[str], None] = print,
) -> int:
    """Write the flight as an animated GIF; returns the number of frames."""
    odom = data.odom
    times = frame_times(float(odom.t[0]), float(odom.t[-1]), fps, speed)
    # The odometry step at or before each frame time: the state the vehicle was in.
    indices = np.clip(np.searchsorted(odom.t, times + 1e-9, side="right") - 1, 0, len(odom.t) - 1)
    scene = build_scene(data)
    frames: list[Image.Image] = []
    every = max(1, len(indices) // 10)  # about ten progress lines, whatever the length
    for i, idx in enumerate(indices, start=1):
        scene.frame(data, int(idx))
        frames.append(scene.image())
        if i % every == 0 or i == len(indices):
            progress(f"frame {i}/{len(indices)}  (t = {odom.t[idx]:.2f} s)")
    save_gif(frames, path, frame_ms(fps))
    return len(frames)
