from __future__ import annotations

import pytest

from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.physics.urdf import vehicle_urdf
from quad_tools.view.shapes import urdf_shapes


def test_the_hummingbird_is_a_box_and_four_rotor_discs() -> None:
    params = load_vehicle(default_vehicle())
    shapes = urdf_shapes(vehicle_urdf(params))
    assert [s.kind for s in shapes] == ["box"] + ["cylinder"] * 4
    assert shapes[0].size == pytest.approx(params.body_size)
    for shape, rotor in zip(shapes[1:], params.rotor_positions, strict=True):
        assert shape.center == pytest.approx(tuple(rotor))
        assert shape.size[0] == pytest.approx(params.rotor_radius)


def test_a_link_on_a_fixed_joint_is_drawn_through_the_joint_origin() -> None:
    urdf = """<robot name="r">
      <link name="base_link"/>
      <link name="camera_link"><visual><origin xyz="0 0 0.01"/><geometry><sphere radius="0.02"/></geometry>
        <material name="m"><color rgba="1 0 0 1"/></material></visual></link>
      <joint name="j" type="fixed"><parent link="base_link"/><child link="camera_link"/>
        <origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/></joint>
      <link name="loose"><visual><geometry><box size="1 1 1"/></geometry></visual></link>
    </robot>"""
    (shape,) = urdf_shapes(urdf)
    assert (shape.kind, shape.link, shape.rgba) == ("sphere", "camera_link", (255, 0, 0, 255))
    assert shape.center == pytest.approx((0.1, 0.0, 0.01))
    assert shape.quaternion == pytest.approx((0.0, 0.0, 0.7071067811865476, 0.7071067811865476))
