# Enceladus (g = 0.113 m/s^2) overrides for the control stack, on top of each node's own params
# file: leap-launch sim --scenario config/scenarios/lean_jump_enceladus.yaml --compose \
#            --params-file config/enceladus.yaml          (doc/jumping.md, "Enceladus")
# At 0.113 m/s^2 the accelerometer's noise is half of g and a robot standing upright tips over
# at ~1 deg/s within the start-up calibration second, which a gyro cannot tell from a bias
# (0.4 deg/s of bias error, 25 deg of tilt over a 60 s flight). So the IMU must come calibrated
# (the scenarios' `sim:` residuals: gyro 0.01 deg/s, accelerometer 0.2 mg), the estimator trusts
# that calibration instead of re-calibrating while standing, and the jump is planned and flown
# for the known gravity instead of one measured with a 0.2 mg accelerometer bias (2 %).
attitude_estimator:
  ros__parameters:
    calibrate_at_start: false     # standing upright at low g is not still enough to calibrate
    initial_bias_std: 3.0e-4      # rad/s (0.017 deg/s): the calibrated gyro's residual
jump_controller:
  ros__parameters:
    gravity: 0.113
    launch_tolerance_deg: 0.0     # the gentle lean tips at ~0.1 rad/s when the push fires: no lead (0.5 fired 0.7 deg steep)
    speed_scale: 1.015            # the slow 60 mm push leaves 1.5 % under its leg-speed target (measured, seed 0)
    balance_point_source: observer  # the estimator's balance offset: the mean lean is up to 2 deg off at low g
flight_controller:
  ros__parameters:
    gravity: 0.113
    attitude_bias_source: observer  # aim with the estimate's static tilt error (bias / g) taken out
landing_controller:
  ros__parameters:
    gravity: 0.113
    upright_rate: 0.03            # rad/s (0.3 at 1 g, x sqrt(g/9.81)): balancing must start nearly still
    attitude_bias_source: observer  # stand up on the true vertical, not the estimate's tilted one
balance_controller:
  ros__parameters:
    gravity: 0.113                # its model (time scale 9x slower than at 1 g)
    lean_time: 0.3                # s (0.08 at 1 g): a gentler lean (~2 s to 20 deg): the foot holds only mu m g = 0.14 N sideways (0.08: it slides, launch 4 deg steep; 1.0: the wheels saturate holding the lean, 5 s)
mode_supervisor:
  ros__parameters:
    timeout:
      leaning: 15.0               # s (3 at 1 g): the gentle lean takes ~4 s
      landing: 30.0               # s (5 at 1 g): standing up on the foot takes ~9x longer
