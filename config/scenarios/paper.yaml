# The flight test of "Interfacing Matlab/Simulink with V-REP for a Controller Design for
# Quadrotor", sec. IV-B, Fig. 7-8: "hover from 1 m to 1.5 m and 10 degree roll angle doublet
# input in 1 sec". Our reading: the vehicle starts at rest at 1 m with the rotors at hover
# speed, the altitude setpoint is 1.5 m from t = 0, and the doublet lasts 1 s in total,
# starting after 1 s: +10 deg on [1.0, 1.5) s, then -10 deg on [1.5, 2.0) s, 0 otherwise.
name: paper
initial_state:
  position: {value: [0.0, 0.0, 1.0], unit: m}
  rotor_speed: hover
duration: {value: 6.0, unit: s}
setpoints:
  altitude:
    - {from: {value: 0.0, unit: s}, value: {value: 1.5, unit: m}}
  roll:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
    - {from: {value: 1.0, unit: s}, value: {value: 10.0, unit: deg}}
    - {from: {value: 1.5, unit: s}, value: {value: -10.0, unit: deg}}
    - {from: {value: 2.0, unit: s}, value: {value: 0.0, unit: deg}}
  pitch:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
  yaw:
    - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
