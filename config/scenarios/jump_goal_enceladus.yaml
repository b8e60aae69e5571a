# Targeted jump at Enceladus gravity: land the foot 20 m ahead (about 31 s of flight), within 1 m,
# then land upright into balancing. Run with --params-file config/enceladus.yaml; calibrated IMU
# (sim: residual biases), as lean_jump_enceladus.yaml.
name: jump_goal_enceladus
duration: 60.0
gravity: 0.113
terrain: {type: flat}
initial_pose: upright
seed: 0
sim: {imu.accel_bias_mg: 0.2, imu.accel_bias_walk_mg: 0.01, imu.gyro_bias_dps: 0.01}
events:
  - {t: 1.5, mode_request: balance}
  - {t: 14.0, jump_goal: [20.0, 0.0, 0.0]}
