# Hover: at rest at 1 m with the rotors at hover speed, hold 1 m and level. The quietest
# run there is; the fault tests use it so that what a fault does is not mixed up with a
# manoeuvre (holding the last command in the middle of the paper's doublet flips the vehicle).
name: hover
initial_state:
  position: {value: [0.0, 0.0, 1.0], unit: m}
  rotor_speed: hover
duration: {value: 10.0, unit: s}
setpoints:
  altitude:
    - {from: {value: 0.0, unit: s}, value: {value: 1.0, unit: m}}
  roll:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
  pitch:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
  yaw:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
