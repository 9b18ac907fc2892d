"""The vehicle as Rerun primitives, read from its URDF: every link's box, cylinder and sphere visuals.

Rerun 0.46 has a URDF loader (rr.urdf.UrdfTree), but it poses the links through named transform
frames of its own (tf-style, under /tf_static), which do not compose with the entity transform the
live view moves the vehicle by. The URDF here is made of primitives, so the view draws them itself:
each visual in base_link's frame, through the chain of joint origins (every joint at its zero, as a
fixed rotor or camera link is), so links added later are drawn without a change here.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from quad_msgs_bridge.rotations import euler_to_matrix, matrix_to_quaternion

GREY = (160, 160, 170, 255)  # a visual without a colour


@dataclass(frozen=True)
class Shape:
    """One visual in base_link's frame. ``size``: a box's full sizes, a cylinder's (radius, length)
    along its own z, a sphere's (radius,)."""

    kind: str  # box, cylinder or sphere
    link: str
    name: str
    center: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]  # x, y, z, w
    size: tuple[float, ...]
    rgba: tuple[int, int, int, int]


def _floats(text: str | None, n: int) -> tuple[float, ...]:
    values = tuple(float(v) for v in (text or "").split())
    return values if len(values) == n else (0.0,) * n


def _origin(elem: ET.Element | None) -> np.ndarray:
    """The 4x4 transform of an <origin xyz rpy> (identity when absent)."""
    m = np.eye(4)
    if elem is None:
        return m
    x, y, z = _floats(elem.get("xyz"), 3)
    roll, pitch, yaw = _floats(elem.get("rpy"), 3)
    m[:3, :3] = euler_to_matrix(roll, pitch, yaw)  # URDF's rpy: fixed axes X, Y, Z = Rz Ry Rx
    m[:3, 3] = (x, y, z)
    return m


def _rgba(visual: ET.Element, materials: dict[str, tuple[int, int, int, int]]) -> tuple[int, int, int, int]:
    material = visual.find("material")
    if material is None:
        return GREY
    color = material.find("color")
    if color is not None:
        r, g, b, a = _floats(color.get("rgba"), 4)
        return (round(r * 255), round(g * 255), round(b * 255), round(a * 255))
    return materials.get(material.get("name", ""), GREY)


def _link_frames(robot: ET.Element, root: str) -> dict[str, np.ndarray]:
    """Each link's transform in the root link's frame, through the joints' origins."""
    children: dict[str, list[tuple[str, np.ndarray]]] = {}
    for joint in robot.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue
        children.setdefault(parent.get("link", ""), []).append((child.get("link", ""), _origin(joint.find("origin"))))
    frames = {root: np.eye(4)}
    todo = [root]
    while todo:
        link = todo.pop()
        for name, origin in children.get(link, []):
            if name not in frames:  # a malformed loop is drawn once, not forever
                frames[name] = frames[link] @ origin
                todo.append(name)
    return frames


def urdf_shapes(urdf: str, root: str = "base_link") -> list[Shape]:
    """Every primitive visual of the URDF text, in ``root``'s frame (meshes are left out)."""
    robot = ET.fromstring(urdf)
    materials: dict[str, tuple[int, int, int, int]] = {}
    for material in robot.findall("material"):
        color = material.find("color")
        if color is not None:
            r, g, b, a = _floats(color.get("rgba"), 4)
            materials[material.get("name", "")] = (round(r * 255), round(g * 255), round(b * 255), round(a * 255))
    frames = _link_frames(robot, root)
    shapes = []
    for link in robot.findall("link"):
        name = link.get("name", "")
        frame = frames.get(name)
        if frame is None:
            continue  # not joined to the root: nowhere to draw it
        for i, visual in enumerate(link.findall("visual")):
            geometry = visual.find("geometry")
            if geometry is None or len(geometry) == 0:
                continue
            shape = geometry[0]
            size: tuple[float, ...]
            if shape.tag == "box":
                size = _floats(shape.get("size"), 3)
            elif shape.tag == "cylinder":
                size = (float(shape.get("radius", 0)), float(shape.get("length", 0)))
            elif shape.tag == "sphere":
                size = (float(shape.get("radius", 0)),)
            else:
                continue
            m = frame @ _origin(visual.find("origin"))
            center = (float(m[0, 3]), float(m[1, 3]), float(m[2, 3]))
            shapes.append(
                Shape(
                    shape.tag,
                    name,
                    visual.get("name") or f"visual_{i}",
                    center,
                    matrix_to_quaternion(m[:3, :3]),
                    size,
                    _rgba(visual, materials),
                )
            )
    return shapes
