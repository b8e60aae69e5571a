# Mode supervisor (leap_control mode_supervisor): guards of the transition table (doc/modes.md).
mode_supervisor:
  ros__parameters:
    tilt_limit_balancing_deg: 25.0   # tilt beyond this for fall_dwell while balancing -> fallen
    tilt_limit_leaning_deg: 40.0     # the same while leaning (a jump lean is ~20 deg)
    fall_dwell: 0.05                 # s
    upright_tilt_deg: 15.0           # "upright" guard (balance/stand go straight to balancing)
    lying_tilt_deg: 60.0             # "lying" guard (roll, stand -> self_righting); band between = hysteresis
    min_dwell: 0.2                   # s in rolling before stand/balance may leave it
    request_timeout: 1.0             # s a request whose guard does not hold yet is kept and retried
    imu_timeout: 0.1                 # s without /imu/data in balancing/leaning -> fallen
    republish_period: 0.05           # s: /leap/mode republished at 20 Hz
    request_hold: 5.0                # s: a request before the first /imu/data waits this long for it
    timeout:                         # s in a mode before its timeout row fires; 0 disables
      self_righting: 15.0            # -> fallen
      leaning: 3.0                   # -> balancing (lean never reached)
      thrust: 1.0                    # -> fallen (no liftoff)
      flight: 0.0                    # disabled: Enceladus flights last a minute
      landing: 5.0                   # -> fallen
      lie_down: 3.0                  # balancing with a requested lie-down that never tipped over -> fallen
