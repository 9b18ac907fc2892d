"""URDF of the vehicle, generated from VehicleParams so the engine and the record never disagree.

Two documents from one generator: ``vehicle_urdf`` is what PyBullet loads (one link: a fixed
link without an inertial would weigh PyBullet's default 1 kg, so the rotors are visuals of
base_link), and ``description_urdf`` is ``robot_description`` for RViz, Foxglove and the live
view: the same base_link (inertial, body, collision), plus a link per frame of quad_sim.frames
(the rotors with their discs, the sensors, the camera) on fixed joints, so a viewer that
draws a URDF places each one where /tf_static says it is.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from quad_msgs_bridge.rotations import quaternion_to_euler

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams
    from quad_sim.frames import FixedFrame
    from quad_sim.sensors.camera_config import CameraParams

ROTOR_DISC_THICKNESS = 0.005  # m, visual only
CAMERA_BOX = (0.02, 0.04, 0.03)  # m, visual only: about a small board camera

_MATERIALS = """\
  <material name="body"><color rgba="0.2 0.2 0.25 1"/></material>
  <material name="cw"><color rgba="0.85 0.2 0.2 0.6"/></material>
  <material name="ccw"><color rgba="0.2 0.4 0.85 0.6"/></material>
  <material name="camera"><color rgba="0.1 0.1 0.1 1"/></material>
"""


def _f(x: float) -> str:
    # repr-precision so the inertia PyBullet reads is the one in the record, bit for bit.
    return repr(float(x))


def vehicle_urdf(params: VehicleParams) -> str:
    """One base_link: inertial at the origin (the centre of mass), a box body, rotor discs (visual only).

    The rotors have no collision shapes: the box is what touches the ground, and the
    simulator relies on its half height as the resting height.
    """
    ixx, iyy, izz = params.inertia
    sx, sy, sz = params.body_size
    discs = []
    for i, (pos, sign) in enumerate(zip(params.rotor_positions, params.reaction_signs, strict=True)):
        material = "cw" if sign > 0 else "ccw"  # +1 reaction sign = clockwise rotor
        discs.append(
            f'    <visual name="rotor_{i}">\n'
            f'      <origin xyz="{_f(pos[0])} {_f(pos[1])} {_f(pos[2])}" rpy="0 0 0"/>\n'
            f'      <geometry><cylinder radius="{_f(params.rotor_radius)}" length="{ROTOR_DISC_THICKNESS}"/>'
            "</geometry>\n"
            f'      <material name="{material}"/>\n'
            "    </visual>\n"
        )
    return (
        '<?xml version="1.0"?>\n'
        f'<robot name="{params.name}">\n'
        f"{_MATERIALS}"
        '  <link name="base_link">\n'
        "    <inertial>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(params.mass)}"/>\n'
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>\n'
        "    </inertial>\n"
        '    <visual name="body">\n'
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{_f(sx)} {_f(sy)} {_f(sz)}"/></geometry>\n'
        '      <material name="body"/>\n'
        "    </visual>\n"
        f"{''.join(discs)}"
        "    <collision>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{_f(sx)} {_f(sy)} {_f(sz)}"/></geometry>\n'
        "    </collision>\n"
        "  </link>\n"
        "</robot>\n"
    )


def _rpy(q: tuple[float, float, float, float]) -> str:
    roll, pitch, yaw = quaternion_to_euler(q)
    return f"{_f(roll)} {_f(pitch)} {_f(yaw)}"


def _joint(frame: FixedFrame) -> str:
    x, y, z = frame.translation
    name = frame.child.replace("/", "_")
    return (
        f'  <joint name="{name}_joint" type="fixed">\n'
        f'    <parent link="{frame.parent}"/>\n'
        f'    <child link="{frame.child}"/>\n'
        f'    <origin xyz="{_f(x)} {_f(y)} {_f(z)}" rpy="{_rpy(frame.rotation)}"/>\n'
        "  </joint>\n"
    )


def description_urdf(params: VehicleParams, camera: CameraParams | None = None, *, prefix: str = "") -> str:
    """robot_description: base_link as the engine has it, and a link on a fixed joint per frame.

    ``prefix`` is the vehicle's frame prefix (``quad0/`` in a swarm, see quad_sim.frames), put
    before every link name so the URDF's links are the frames /tf names.
    """
    from quad_sim.frames import CAMERA_LINK, vehicle_frames

    ixx, iyy, izz = params.inertia
    sx, sy, sz = params.body_size
    rotors = dict(zip(params.rotor_names, params.reaction_signs.tolist(), strict=True))
    links = []
    for frame in vehicle_frames(params, camera, prefix=prefix):
        local = frame.child[len(prefix) :]
        visual = ""
        if local in rotors:
            material = "cw" if rotors[local] > 0 else "ccw"
            visual = (
                f'    <visual name="{local}">\n'
                f'      <geometry><cylinder radius="{_f(params.rotor_radius)}" length="{ROTOR_DISC_THICKNESS}"/>'
                "</geometry>\n"
                f'      <material name="{material}"/>\n'
                "    </visual>\n"
            )
        elif local == CAMERA_LINK:
            bx, by, bz = CAMERA_BOX
            visual = (
                '    <visual name="camera">\n'
                f'      <geometry><box size="{bx} {by} {bz}"/></geometry>\n'
                '      <material name="camera"/>\n'
                "    </visual>\n"
            )
        links.append(f'  <link name="{frame.child}">\n{visual}  </link>\n{_joint(frame)}')
    return (
        '<?xml version="1.0"?>\n'
        f'<robot name="{params.name}">\n'
        f"{_MATERIALS}"
        f'  <link name="{prefix}base_link">\n'
        "    <inertial>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(params.mass)}"/>\n'
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>\n'
        "    </inertial>\n"
        '    <visual name="body">\n'
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{_f(sx)} {_f(sy)} {_f(sz)}"/></geometry>\n'
        '      <material name="body"/>\n'
        "    </visual>\n"
        "    <collision>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{_f(sx)} {_f(sy)} {_f(sz)}"/></geometry>\n'
        "    </collision>\n"
        "  </link>\n"
        f"{''.join(links)}"
        "</robot>\n"
    )


def write_urdf(params: VehicleParams, directory: str | Path) -> Path:
    """Write `<name>.urdf` into an existing directory and return its path."""
    path = Path(directory) / f"{params.name}.urdf"
    path.write_text(vehicle_urdf(params), encoding="utf-8")
    return path
