# No aerodynamic effects: the default. The simulator then takes exactly the code path it has
# without effects (rotor thrust and reaction torque only). The values are outdoor.yaml's, so
# that turning one effect on is a change of one word; they are validated but unused.
name: none
rotor_drag:
  enabled: false
  coefficient: {value: 8.06428e-5, unit: N/(m/s)/(rad/s)}
  rolling_moment_coefficient: {value: 1.0e-6, unit: N m/(m/s)/(rad/s)}
body_drag:
  enabled: false
  linear: {value: [0.0, 0.0, 0.0], unit: N/(m/s)}
  quadratic: {value: [5.0e-3, 5.0e-3, 1.0e-2], unit: N/(m/s)^2}
ground_effect:
  enabled: false
  max_ratio: 1.5
wind:
  enabled: false
  mean: {value: [3.0, 0.0, 0.0], unit: m/s}
  gust_std: {value: [0.59, 0.59, 0.30], unit: m/s}
  gust_correlation_time: {value: [7.7, 7.7, 1.0], unit: s}
rotor_inertia:
  enabled: false
  inertia: {value: 7.66875e-6, unit: kg m^2}
