# Hover 1 m over the landing pad of the fiducials world, the position loop closed on the AprilTag
# under it: quadsim fly --scenario pad_hover --world fiducials --sensors camera_down
#   --position-source fiducial (docs/localisation.md). On the ground truth it is a plain hold.
name: pad_hover
initial_state:
  position: {value: [1.6, 0.0, 1.0], unit: m}
  rotor_speed: hover
trajectory:
  type: waypoints
  file: pad
tracking:
  settle_time: {value: 2.0, unit: s}
