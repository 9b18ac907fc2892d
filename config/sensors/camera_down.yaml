# The ideal suite plus a downward camera, for landing-pad work: colour and depth at 30 Hz, 320x240,
# 60 deg across, under the body centre and looking straight down (pitch 90 deg: the image top is ahead).
# src/quad_sim/quad_sim/sensors/camera.py; the frames are in docs/sensors-and-aerodynamics.md.
name: camera_down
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
# mount_rpy turns base_link into the camera's body frame (x along the view): a positive pitch
# looks down. The optical frame camera_optical (z forward, x right, y down) follows from it.
camera:
  enabled: true
  rate: {value: 30.0, unit: Hz}
  width: {value: 320, unit: pixels}
  height: {value: 240, unit: pixels}
  horizontal_fov: {value: 60.0, unit: deg}
  near: {value: 0.05, unit: m}
  far: {value: 50.0, unit: m}
  mount_position: {value: [0.0, 0.0, -0.03], unit: m}
  mount_rpy: {value: [0.0, 90.0, 0.0], unit: deg}
  # Image noise, white per pixel and frame: colour in 8-bit levels, depth (m) the std dev at 1 m,
  # growing with the range squared. 0: the rendered pixels as they are.
  colour_noise: {value: 0.0, unit: levels}
  depth_noise: {value: 0.0, unit: m}
