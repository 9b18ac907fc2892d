# Noise-free sensors: the IMU is ideal (imu.enabled false means "no noise"; the IMU itself is
# always there). GPS and barometer are off, so a run publishes what it always did; turn them
# on to get exact fixes and pressures of the ground truth.
name: ideal
imu:
  enabled: false
  gyro_noise_density: {value: 0.0, unit: rad/s/sqrt(Hz)}
  gyro_random_walk: {value: 0.0, unit: rad/s^2/sqrt(Hz)}
  gyro_bias_correlation_time: {value: 1000.0, unit: s}
  gyro_turn_on_bias_sigma: {value: 0.0, unit: rad/s}
  accel_noise_density: {value: 0.0, unit: m/s^2/sqrt(Hz)}
  accel_random_walk: {value: 0.0, unit: m/s^3/sqrt(Hz)}
  accel_bias_correlation_time: {value: 300.0, unit: s}
  accel_turn_on_bias_sigma: {value: 0.0, unit: m/s^2}
gps:
  enabled: false
  rate: {value: 5.0, unit: Hz}
  origin_latitude: {value: 47.3667, unit: deg}
  origin_longitude: {value: 8.5500, unit: deg}
  origin_altitude: {value: 500.0, unit: m}
  horizontal_noise: {value: 0.0, unit: m}
  vertical_noise: {value: 0.0, unit: m}
  horizontal_velocity_noise: {value: 0.0, unit: m/s}
  vertical_velocity_noise: {value: 0.0, unit: m/s}
  horizontal_drift_sigma: {value: 0.0, unit: m}
  vertical_drift_sigma: {value: 0.0, unit: m}
  drift_correlation_time: {value: 60.0, unit: s}
baro:
  enabled: false
  rate: {value: 50.0, unit: Hz}
  ground_altitude: {value: 500.0, unit: m}
  sea_level_pressure: {value: 101325.0, unit: Pa}
  pressure_noise: {value: 0.0, unit: Pa}
  drift_sigma: {value: 0.0, unit: Pa}
  drift_correlation_time: {value: 100.0, unit: s}
