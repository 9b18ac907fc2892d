# A circle of radius 1 m around (0, 0) at 1.5 m, 1 m/s anticlockwise seen from above, for 20 s.
# The vehicle starts at rest hovering at (1, 0, 1.5), the circle's start; the reference speeds
# up from rest over the ramp (a degree-7 smoothstep of the phase, so jerk and snap stay smooth),
# after which its phase is (1 m/s / 1 m) (t - ramp / 2): the circle's own equation.
name: circle
initial_state:
  position: {value: [1.0, 0.0, 1.5], unit: m}
  rotor_speed: hover
duration: {value: 20.0, unit: s}
trajectory:
  type: circle
  center: {value: [0.0, 0.0], unit: m}
  radius: {value: 1.0, unit: m}
  altitude: {value: 1.5, unit: m}
  speed: {value: 1.0, unit: m/s}
  direction: counter_clockwise
  ramp: {value: 2.0, unit: s}
# Errors are scored from the end of the first lap on (the default for a periodic path:
# ramp / 2 + 2 pi r / v = 7.28 s).
