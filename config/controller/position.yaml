# Position controller gains (quad_controller/position.py; the derivation is in
# docs/position-control.md). The structure is PX4's multicopter position control on top of
# the paper's altitude and attitude loops: horizontal position error -> velocity setpoint,
# velocity error -> acceleration setpoint, acceleration -> roll and pitch through the yaw and
# the tilt limit. z goes to the paper's altitude loop unchanged (Table II).
# The gains are PX4's defaults. The paper's attitude loops (wn 5 rad/s, damping 0.6) leave the
# outer loop little room: in the linear model of docs/position-control.md these gains give a
# least damping of 0.54, while position kp 1.5 with vel_kp 3 (which tracks the circle tighter)
# leaves a mode at 3.4 rad/s with damping 0.015 that rings for seconds after a waypoint step.
position:
  # Position error -> velocity setpoint: (m/s) per m (PX4: MPC_XY_P).
  kp: {value: 0.95, unit: 1/s}
  # Velocity error -> acceleration setpoint: (m/s^2) per (m/s) (PX4: MPC_XY_VEL_P_ACC).
  vel_kp: {value: 1.8, unit: 1/s}
  # (m/s^2) per (m/s s) (PX4: MPC_XY_VEL_I_ACC): takes out a steady push such as wind.
  vel_ki: {value: 0.4, unit: 1/s^2}
  # (m/s^2) per (m/s^2), on the acceleration error (the reference's acceleration minus the
  # measured velocity's rate). PX4's MPC_XY_VEL_D_ACC is 0.2 on the measured rate alone; here it
  # is off: on this vehicle it did not help.
  vel_kd: {value: 0.0, unit: "1"}
  # Bound on the integral state (m/s x s): 2 m x vel_ki = 0.8 m/s^2, about 4.7 deg of tilt.
  vel_integral_limit: {value: 2.0, unit: m}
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
# What pushes the vehicle besides its own thrust (wind, drag): its measured acceleration minus
# what the thrust along its measured body z axis explains, low-passed, subtracted from the
# acceleration setpoint (the idea of incremental nonlinear dynamic inversion, Smeur et al. 2018).
# In the outdoor wind a hover holds within ~0.1 m with it; the velocity integral alone, limited
# by how slow the paper's attitude loops let the outer loop be, leaves ~0.4 m after 2 s.
disturbance_observer:
  enabled: true
  time_constant: {value: 0.2, unit: s}
