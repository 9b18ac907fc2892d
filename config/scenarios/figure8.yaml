# A figure eight (a lemniscate of Gerono) 3 m wide and 1.5 m across at 1.5 m, flown at 1 m/s on
# average, for 25 s. It starts at its crossing point, the origin, at rest.
name: figure8
initial_state:
  position: {value: [0.0, 0.0, 1.5], unit: m}
  rotor_speed: hover
duration: {value: 25.0, unit: s}
trajectory:
  type: figure8
  center: {value: [0.0, 0.0], unit: m}
  width: {value: 3.0, unit: m}
  altitude: {value: 1.5, unit: m}
  speed: {value: 1.0, unit: m/s}
  ramp: {value: 2.0, unit: s}
