# A world for the fiducial estimator (src/quad_estimators/quad_estimators/fiducial.py): the
# checkerboard ground, a landing pad with AprilTag 36h11 id 0 lying flat at its centre, and
# upright tags on the faces of three boxes, all in view of the default camera (forward along
# +x, 20 deg down) from the paper's start at (0, 0, 1) m. Objects stay clear of where vehicles
# start (the origin, a line along +x, a grid towards +y), as in checkerboard.yaml.
#
# A tag's size is the outer side of its black border (its printed square, with a one-cell
# white quiet zone, is 10/8 of that); its position is the centre of the printed face; rpy
# (ZYX) turns the tag frame (x right, y up as printed, z out of the face) into the world:
# [0, 0, 0] lies flat facing up, [90, 0, -90] deg stands upright facing -x. A tag is a 2 mm
# plate behind its face with no collision shape: put its face 2 mm off the surface it is on.
# The loader is src/quad_sim/quad_sim/physics/scenery.py (Tag).
name: fiducials
ground:
  kind: checkerboard
  size: {value: 60.0, unit: m}
  square_size: {value: 0.5, unit: m}
  colours: [[0.92, 0.92, 0.92], [0.12, 0.12, 0.12]]
objects:
  - type: landing_pad
    size: {value: 1.0, unit: m}
    thickness: {value: 0.02, unit: m}
    position: {value: [1.6, 0.0, 0.0], unit: m}
    yaw: {value: 0.0, unit: deg}
  - type: tag
    id: 0
    size: {value: 0.6, unit: m}
    position: {value: [1.6, 0.0, 0.022], unit: m}   # on the pad's top face (0.02 m) + 2 mm
    rpy: {value: [0.0, 0.0, 0.0], unit: deg}
  - type: box
    size: {value: [1.0, 1.0, 1.0], unit: m}
    position: {value: [4.5, 1.6, 0.0], unit: m}
    yaw: {value: 0.0, unit: deg}
    colour: [0.85, 0.25, 0.15]
  - type: tag
    id: 1
    size: {value: 0.5, unit: m}
    position: {value: [3.998, 1.6, 0.5], unit: m}   # on the box's -x face (x = 4.0)
    rpy: {value: [90.0, 0.0, -90.0], unit: deg}
  - type: box
    size: {value: [1.0, 1.0, 1.2], unit: m}
    position: {value: [4.5, -1.6, 0.0], unit: m}
    yaw: {value: 0.0, unit: deg}
    colour: [0.2, 0.45, 0.85]
  - type: tag
    id: 2
    size: {value: 0.5, unit: m}
    position: {value: [3.998, -1.6, 0.6], unit: m}  # on the box's -x face (x = 4.0)
    rpy: {value: [90.0, 0.0, -90.0], unit: deg}
  - type: box
    size: {value: [1.0, 1.0, 1.6], unit: m}
    position: {value: [7.0, 0.9, 0.0], unit: m}
    yaw: {value: 0.0, unit: deg}
    colour: [0.2, 0.75, 0.3]
  - type: tag
    id: 3
    size: {value: 0.6, unit: m}
    position: {value: [6.498, 0.9, 0.9], unit: m}   # on the box's -x face (x = 6.5)
    rpy: {value: [90.0, 0.0, -90.0], unit: deg}
