# Hover with position hold: the position loop holds (0, 0, 1.5) for 12 s (try it with --aero outdoor).
name: hold
initial_state:
  position: {value: [0.0, 0.0, 1.5], unit: m}
  rotor_speed: hover
trajectory:
  type: waypoints
  file: hold
