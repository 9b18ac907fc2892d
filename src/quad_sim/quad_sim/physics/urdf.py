"""URDF of the vehicle, generated from VehicleParams so the engine and the record never disagree.

This is what PyBullet loads: one link, since a fixed link without an inertial would weigh
PyBullet's default 1 kg, so the rotors are visuals of base_link. robot_description, the same
base_link with a link per frame on fixed joints, is quad_sim.world.description's.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams

ROTOR_DISC_THICKNESS = 0.005  # m, visual only

# rgba of each material; the ray caster (quad_sim.sensors.raycast_scene) colours the vehicle from here too.
MATERIAL_RGBA: dict[str, tuple[float, float, float, float]] = {
    "body": (0.2, 0.2, 0.25, 1.0),
    "cw": (0.85, 0.2, 0.2, 0.6),
    "ccw": (0.2, 0.4, 0.85, 0.6),
    "camera": (0.1, 0.1, 0.1, 1.0),
}
MATERIAL_COLOURS = {name: rgba[:3] for name, rgba in MATERIAL_RGBA.items()}
MATERIALS = "".join(
    f'  <material name="{name}"><color rgba="{" ".join(f"{c:g}" for c in rgba)}"/></material>\n'
    for name, rgba in MATERIAL_RGBA.items()
)


def number(x: float) -> str:
    # repr-precision so the inertia PyBullet reads is the one in the record, bit for bit.
    return repr(float(x))


def vehicle_urdf(params: VehicleParams) -> str:
    """One base_link: inertial at the origin (the centre of mass), a box body, rotor discs (visual only).

    The rotors have no collision shapes: the box is what touches the ground, and the
    simulator relies on its half height as the resting height.
    """
    discs = []
    for i, (pos, sign) in enumerate(zip(params.rotor_positions, params.reaction_signs, strict=True)):
        material = "cw" if sign > 0 else "ccw"  # +1 reaction sign = clockwise rotor
        discs.append(
            f'    <visual name="rotor_{i}">\n'
            f'      <origin xyz="{number(pos[0])} {number(pos[1])} {number(pos[2])}" rpy="0 0 0"/>\n'
            f'      <geometry><cylinder radius="{number(params.rotor_radius)}" length="{ROTOR_DISC_THICKNESS}"/>'
            "</geometry>\n"
            f'      <material name="{material}"/>\n'
            "    </visual>\n"
        )
    inertial, body, collision = base_link_parts(params)
    return (
        '<?xml version="1.0"?>\n'
        f'<robot name="{params.name}">\n'
        f"{MATERIALS}"
        '  <link name="base_link">\n'
        f"{inertial}{body}{''.join(discs)}{collision}"
        "  </link>\n"
        "</robot>\n"
    )


def base_link_parts(params: VehicleParams) -> tuple[str, str, str]:
    """base_link's inertial, body visual and collision elements: the one source of both URDFs'
    (quad_sim.world.description's robot_description has the engine's base_link, tested)."""
    ixx, iyy, izz = params.inertia
    sx, sy, sz = params.body_size
    box = f'<geometry><box size="{number(sx)} {number(sy)} {number(sz)}"/></geometry>'
    inertial = (
        "    <inertial>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <mass value="{number(params.mass)}"/>\n'
        f'      <inertia ixx="{number(ixx)}" ixy="0" ixz="0" iyy="{number(iyy)}" iyz="0" izz="{number(izz)}"/>\n'
        "    </inertial>\n"
    )
    origin = '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
    body = f'    <visual name="body">\n{origin}      {box}\n      <material name="body"/>\n    </visual>\n'
    collision = f"    <collision>\n{origin}      {box}\n    </collision>\n"
    return inertial, body, collision


def write_urdf(params: VehicleParams, directory: str | Path) -> Path:
    """Write `<name>.urdf` into an existing directory and return its path."""
    path = Path(directory) / f"{params.name}.urdf"
    path.write_text(vehicle_urdf(params), encoding="utf-8")
    return path
