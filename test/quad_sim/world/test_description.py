"""robot_description: the engine's base_link, and a link per frame of the tree on fixed joints."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.physics.urdf import vehicle_urdf


def _origins(root: ET.Element) -> dict[str, tuple[str, list[float], list[float]]]:
    """child link -> (parent, xyz, rpy) of every joint."""
    out = {}
    for joint in root.findall("joint"):
        origin = joint.find("origin")
        assert origin is not None and joint.get("type") == "fixed"
        xyz = [float(v) for v in origin.get("xyz", "").split()]
        rpy = [float(v) for v in origin.get("rpy", "").split()]
        out[joint.find("child").get("link")] = (joint.find("parent").get("link"), xyz, rpy)  # type: ignore[union-attr]
    return out


@pytest.mark.parametrize("prefix", ["", "quad1/"])
def test_description_is_the_engines_body_plus_one_link_per_frame(params: VehicleParams, prefix: str) -> None:
    from quad_sim.sensors.camera_config import CameraParams
    from quad_sim.world.description import description_urdf
    from quad_sim.world.frames import vehicle_frames

    camera = CameraParams(enabled=True)
    root = ET.fromstring(description_urdf(params, camera, prefix=prefix))
    engine = ET.fromstring(vehicle_urdf(params))
    base = root.find("link")
    assert base is not None and base.get("name") == f"{prefix}base_link"
    # The same inertial and collision as the engine loads.
    for tag in ("inertial", "collision"):
        assert ET.tostring(base.find(tag)) == ET.tostring(engine.find(f"link/{tag}"))  # type: ignore[arg-type]
    frames = vehicle_frames(params, camera, prefix=prefix)
    names = [link.get("name") for link in root.findall("link")]
    assert names == [f"{prefix}base_link"] + [f.child for f in frames]
    joints = _origins(root)
    for frame in frames:
        parent, xyz, _rpy = joints[frame.child]
        assert parent == frame.parent and xyz == pytest.approx(frame.translation)
    # The rotors carry their discs, where the engine's visuals put them.
    for name, pos in zip(params.rotor_names, params.rotor_positions, strict=True):
        assert joints[f"{prefix}{name}"][1] == pytest.approx(pos)
        link = next(link for link in root.findall("link") if link.get("name") == f"{prefix}{name}")
        assert link.find("visual/geometry/cylinder") is not None


def test_description_camera_joint_is_the_mount(params: VehicleParams) -> None:
    from quad_sim.sensors.camera_config import CameraParams
    from quad_sim.world.description import description_urdf

    camera = CameraParams(enabled=True, mount_position=(0.05, 0.01, -0.03), mount_rpy=(0.1, 0.35, -0.2))
    joints = _origins(ET.fromstring(description_urdf(params, camera)))
    parent, xyz, rpy = joints["camera_link"]
    assert parent == "base_link" and xyz == pytest.approx(camera.mount_position)
    assert rpy == pytest.approx(camera.mount_rpy, abs=1e-12)
    parent, xyz, rpy = joints["camera_optical"]
    assert parent == "camera_link" and xyz == [0.0, 0.0, 0.0]
    # REP-103's optical frame: roll -90 deg, yaw -90 deg from a forward-looking x.
    assert rpy == pytest.approx([-np.pi / 2, 0.0, -np.pi / 2], abs=1e-12)
    assert "camera_link" not in ET.tostring(ET.fromstring(description_urdf(params)), encoding="unicode")


def test_pybullet_reads_the_description_with_the_engines_base(params: VehicleParams, tmp_path: Path) -> None:
    from quad_sim.sensors.camera_config import CameraParams
    from quad_sim.world.description import description_urdf

    path = tmp_path / "description.urdf"
    path.write_text(description_urdf(params, CameraParams(enabled=True)), encoding="utf-8")
    cid = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(path), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
        info = p.getDynamicsInfo(body, -1, physicsClientId=cid)
        assert info[0] == pytest.approx(params.mass) and info[2] == pytest.approx(params.inertia, rel=1e-9)
        assert p.getNumJoints(body, physicsClientId=cid) == 4 + 2 + 2  # rotors, imu/gps, camera + optical
    finally:
        p.disconnect(physicsClientId=cid)
