# PID gains of "Interfacing Matlab/Simulink with V-REP for a Controller Design for
# Quadrotor", Table II, in the controller's units: the altitude PID maps metres of error
# to a vertical acceleration (m/s^2), the attitude PIDs map radians of error to an angular
# acceleration (rad/s^2) that the controller multiplies by the inertia. Derivatives act on
# the measurement (-vz, -p, -q, -r), so a setpoint step gives no derivative kick.
altitude:
  kp: {value: 16.0, unit: 1/s^2}
  ki: {value: 1.0, unit: 1/s^3}
  kd: {value: 10.0, unit: 1/s}
  # Integral state bound: 2 m s x ki = 2 m/s^2, enough to absorb a 20 % error in mass or cT.
  integral_limit: {value: 2.0, unit: m s}
  # Keeps the thrust request within what the rotors can give both ways: max thrust gives
  # about +19 m/s^2, min thrust about -9.4 m/s^2.
  output_limit: {value: 8.0, unit: m/s^2}
roll:
  kp: {value: 25.0, unit: 1/s^2}
  ki: {value: 0.0, unit: 1/s^3}
  kd: {value: 6.0, unit: 1/s}
  integral_limit: {value: 0.2, unit: rad s}
  # Full differential thrust around hover gives about 100 rad/s^2; stay inside it.
  output_limit: {value: 60.0, unit: rad/s^2}
pitch:
  kp: {value: 25.0, unit: 1/s^2}
  ki: {value: 0.0, unit: 1/s^3}
  kd: {value: 6.0, unit: 1/s}
  integral_limit: {value: 0.2, unit: rad s}
  output_limit: {value: 60.0, unit: rad/s^2}
# Yaw is not in Table II ("similar to roll"). It is kept gentle (wn 3.2 rad/s, damping 0.63
# instead of 5 rad/s, 0.6): Izz is 1.45 x Ixx and yaw torque comes from cQ w^2 (cQ/cT =
# 0.035 m) instead of the lever L cT w^2 (L = 0.17 m), about 5x weaker, so the same angular
# acceleration costs ~7x more differential w^2 and would steal range from roll and pitch.
yaw:
  kp: {value: 10.0, unit: 1/s^2}
  ki: {value: 0.0, unit: 1/s^3}
  kd: {value: 4.0, unit: 1/s}
  integral_limit: {value: 0.2, unit: rad s}
  # Full yaw authority around hover is about 30 rad/s^2.
  output_limit: {value: 10.0, unit: rad/s^2}
# Roll and pitch setpoints are clamped to this.
max_tilt: {value: 30.0, unit: deg}
# thrust = m (g + u_z) / (cos roll cos pitch) uses at most this tilt, so that the thrust
# request stays bounded if the vehicle tips over.
max_tilt_compensation: {value: 60.0, unit: deg}
filter:
  # Complementary filter time constant: alpha = tau / (tau + dt) at every sample, so the blend
  # does not depend on the rate. The paper's 0.98 is tau = 0.098 s at 500 Hz but 2.45 s at
  # V-REP's 50 ms step. In flight without drag the accelerometer reads ~(0, 0, T/m) at any
  # attitude, i.e. "roll 0", so every finite tau drags the estimate towards 0 during the
  # doublet and the true roll overshoots the setpoint. Measured on paper.yaml with the
  # closed-loop model of test/quad_controller/test_closed_loop.py (500 Hz, ideal IMU):
  #   tau s   | true roll max [1, 1.5) s | true roll min [1.5, 2) s | max |est - true|
  #   0.098   |  12.00 deg               |  +2.73 deg               | 12.4 deg
  #   0.5     |  10.38                   |  -3.46                   |  5.7
  #   1       |  10.01                   |  -5.65                   |  3.4
  #   2       |   9.81                   |  -7.06                   |  1.9
  #   3       |   9.73                   |  -7.59                   |  1.3
  #   5       |   9.67                   |  -8.05                   |  0.84
  #   10      |   9.63                   |  -8.40                   |  0.46
  #   1e6     |   9.58                   |  -8.77  (gyro only)      |  0.05
  # The second half of the doublet needs tau >= ~5 s to reach -8 deg. 5 s is chosen as the
  # shortest that does: the accelerometer is only a true attitude reference at rest or in
  # drag-balanced steady flight, and there a gyro bias b leaves an error of b tau (0.5 deg/s
  # turn-on bias, RotorS, gives 2.5 deg), so tau should not be longer than needed.
  time_constant: {value: 5.0, unit: s}
