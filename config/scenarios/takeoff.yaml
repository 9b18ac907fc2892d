# Take-off: on the ground with the rotors idling (speed of the minimum thrust), climb to
# 1 m and hold level.
name: takeoff
initial_state:
  position: {value: [0.0, 0.0, 0.0], unit: m}
  rotor_speed: idle
duration: {value: 6.0, unit: s}
setpoints:
  altitude:
    - {from: {value: 0.0, unit: s}, value: {value: 1.0, unit: m}}
  roll:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
  pitch:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
  yaw:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
