# Hover with position hold: the position loop holds (0, 0, 1.5) for 12 s (try it with --aero outdoor).
name: hold
initial_state:
  position: {value: [0.0, 0.0, 1.5], unit: m}
  rotor_speed: hover
trajectory:
  type: waypoints
  file: hold
# Scored from 2 s on: a hover that starts at rest in the outdoor wind is pushed off first.
tracking:
  settle_time: {value: 2.0, unit: s}
