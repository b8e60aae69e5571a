# The paper's lean jump liftoff (1.24, 0, 3.40) m/s at Enceladus gravity: over 40 m high and
# 60 m long (about a minute of flight), then an upright landing on the foot (doc/jumping.md).
# Run with the Enceladus overrides: --params-file config/enceladus.yaml. The IMU is a calibrated
# one (sim: residual biases): at 0.113 m/s^2 1 mg of accelerometer bias is 5 deg of tilt.
name: lean_jump_enceladus
duration: 95.0
gravity: 0.113
terrain: {type: flat}
initial_pose: upright
seed: 0
sim: {imu.accel_bias_mg: 0.2, imu.accel_bias_walk_mg: 0.01, imu.gyro_bias_dps: 0.01}
events:
  - {t: 1.5, mode_request: balance}       # after the estimator has measured gravity (0.5 s) and settled
  - {t: 14.0, jump_velocity: [1.24, 0.0, 3.40]}
