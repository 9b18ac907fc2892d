"""The generated URDF carries the record's mass, inertia and geometry, and PyBullet reads it so."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.physics.urdf import vehicle_urdf, write_urdf


def test_urdf_content(params: VehicleParams) -> None:
    root = ET.fromstring(vehicle_urdf(params))
    links = root.findall("link")
    assert [link.get("name") for link in links] == ["base_link"]
    inertial = links[0].find("inertial")
    assert inertial is not None
    assert float(inertial.find("mass").get("value")) == params.mass  # type: ignore[union-attr]
    inertia = inertial.find("inertia")
    assert inertia is not None
    assert [float(inertia.get(k)) for k in ("ixx", "iyy", "izz")] == list(params.inertia)  # type: ignore[arg-type]
    assert inertial.find("origin").get("xyz") == "0 0 0"  # type: ignore[union-attr]
    box = links[0].find("collision/geometry/box")
    assert box is not None and [float(x) for x in box.get("size").split()] == list(params.body_size)  # type: ignore[union-attr]
    discs = [v for v in links[0].findall("visual") if v.find("geometry/cylinder") is not None]
    assert len(discs) == 4
    for disc, pos in zip(discs, params.rotor_positions, strict=True):
        xyz = [float(x) for x in disc.find("origin").get("xyz").split()]  # type: ignore[union-attr]
        assert xyz == pytest.approx(pos)
        assert float(disc.find("geometry/cylinder").get("radius")) == params.rotor_radius  # type: ignore[union-attr]


def test_pybullet_loads_it_with_our_inertia(params: VehicleParams, tmp_path: Path) -> None:
    path = write_urdf(params, tmp_path)
    assert path.is_file() and path.suffix == ".urdf"
    cid = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(path), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
        info = p.getDynamicsInfo(body, -1, physicsClientId=cid)
        assert info[0] == pytest.approx(params.mass)
        assert info[2] == pytest.approx(params.inertia, rel=1e-9)
        assert np.allclose(info[3], 0.0)  # inertial frame at the link origin
        assert len(p.getVisualShapeData(body, physicsClientId=cid)) == 5  # body + 4 discs
    finally:
        p.disconnect(physicsClientId=cid)
