"""robot_description: the vehicle's URDF for RViz, Foxglove and the live view.

The engine's own base_link (physics/urdf.py: the same inertial, body and collision), plus a
link per frame of the frame tree (world/frames.py: the rotors with their discs, the sensors,
the camera) on fixed joints, so a viewer that draws a URDF places each one where /tf_static
says it is.
"""

from __future__ import annotations

from quad_msgs_bridge.rotations import quaternion_to_euler
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.physics.urdf import MATERIALS, ROTOR_DISC_THICKNESS, base_link_parts, number
from quad_sim.sensors.camera_config import CameraParams

from .frames import CAMERA_LINK, FixedFrame, vehicle_frames

CAMERA_BOX = (0.02, 0.04, 0.03)  # m, visual only: about a small board camera


def _rpy(q: tuple[float, float, float, float]) -> str:
    roll, pitch, yaw = quaternion_to_euler(q)
    return f"{number(roll)} {number(pitch)} {number(yaw)}"


def _joint(frame: FixedFrame) -> str:
    x, y, z = frame.translation
    name = frame.child.replace("/", "_")
    return (
        f'  <joint name="{name}_joint" type="fixed">\n'
        f'    <parent link="{frame.parent}"/>\n'
        f'    <child link="{frame.child}"/>\n'
        f'    <origin xyz="{number(x)} {number(y)} {number(z)}" rpy="{_rpy(frame.rotation)}"/>\n'
        "  </joint>\n"
    )


def description_urdf(params: VehicleParams, camera: CameraParams | None = None, *, prefix: str = "") -> str:
    """robot_description: base_link as the engine has it, and a link on a fixed joint per frame.

    ``prefix`` is the vehicle's frame prefix (``quad0/`` in a swarm, see quad_sim.world.frames), put
    before every link name so the URDF's links are the frames /tf names.
    """
    rotors = dict(zip(params.rotor_names, params.reaction_signs.tolist(), strict=True))
    links = []
    for frame in vehicle_frames(params, camera, prefix=prefix):
        local = frame.child[len(prefix) :]
        visual = ""
        if local in rotors:
            material = "cw" if rotors[local] > 0 else "ccw"
            visual = (
                f'    <visual name="{local}">\n'
                f'      <geometry><cylinder radius="{number(params.rotor_radius)}" length="{ROTOR_DISC_THICKNESS}"/>'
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
    inertial, body, collision = base_link_parts(params)
    return (
        '<?xml version="1.0"?>\n'
        f'<robot name="{params.name}">\n'
        f"{MATERIALS}"
        f'  <link name="{prefix}base_link">\n'
        f"{inertial}{body}{collision}"
        "  </link>\n"
        f"{''.join(links)}"
        "</robot>\n"
    )
