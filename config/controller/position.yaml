# Position controller gains (quad_controller/position.py; the derivation is in
# docs/position-control.md). The structure is PX4's multicopter position control on top of
# the paper's altitude and attitude loops: horizontal position error -> velocity setpoint,
# velocity error -> acceleration setpoint, acceleration -> roll and pitch through the yaw and
# the tilt limit. z goes to the paper's altitude loop unchanged (Table II).
position:
  # Position error -> velocity setpoint: (m/s) per m (PX4: MPC_XY_P, default 0.95).
  kp: {value: 1.5, unit: 1/s}
  # Velocity error -> acceleration setpoint: (m/s^2) per (m/s) (PX4: MPC_XY_VEL_P_ACC, 1.8).
  vel_kp: {value: 3.0, unit: 1/s}
  # (m/s^2) per (m/s s) (PX4: MPC_XY_VEL_I_ACC, 0.4): takes out a steady push such as wind.
  vel_ki: {value: 0.8, unit: 1/s^2}
  # (m/s^2) per (m/s^2), on the measured velocity's rate (PX4: MPC_XY_VEL_D_ACC, 0.2).
  vel_kd: {value: 0.0, unit: "1"}
  # Bound on the integral state (m/s x s): 1 m x vel_ki = 0.8 m/s^2, about 4.7 deg of tilt.
  vel_integral_limit: {value: 1.0, unit: m}
  # The velocity setpoint's horizontal norm (PX4: MPC_XY_VEL_MAX, 12 m/s on a larger vehicle).
  max_speed: {value: 3.0, unit: m/s}
  # The thrust vector's tilt from vertical (PX4: MPC_TILTMAX_AIR, 45 deg). Below the attitude
  # loops' own clamp of 30 deg (pid.yaml max_tilt), so the position loop saturates first and
  # knows it (its anti-windup stops integrating).
  max_tilt: {value: 25.0, unit: deg}
# What the reference's own motion adds on top of the feedback.
feedforward:
  # The reference velocity into the velocity setpoint, its acceleration into the acceleration setpoint.
  velocity: true
  acceleration: true
  # The attitude loops answer a tilt command as a second-order lag (Table II's roll loop:
  # phi'' + kd phi' + kp phi = kp phi_ref, wn = sqrt(kp) = 5 rad/s, damping kd / (2 wn) = 0.6).
  # With this on, the acceleration feed-forward is passed through that lag's inverse,
  # a + (2 damping / wn) jerk + snap / wn^2, jerk and snap taken from the reference's
  # acceleration step to step. A unit test checks that these two numbers are pid.yaml's.
  attitude_lag: true
  natural_frequency: {value: 5.0, unit: rad/s}
  damping: {value: 0.6, unit: "1"}
