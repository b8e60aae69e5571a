"""BalancePoint (leap_control.jump_planner): the attitude estimate's static tilt error, from where
the robot balances still; the jump controller leans by it so the launch leaves as planned."""
import math

import numpy as np
import pytest

from leap_control.jump_planner import BalancePoint

MODEL = (0.0, math.radians(-1.55))     # the model's balance lean (CoM 5 mm off the leg axis)


def test_bias_is_the_mean_still_lean_less_the_model_lean():
    bp = BalancePoint(MODEL)
    rng = np.random.default_rng(0)
    true_bias = np.radians([2.0, 2.5])
    for _ in range(1000):          # 2 s balancing, wobbling by 0.3 deg
        bp.update(np.array(MODEL) + true_bias + rng.normal(0, math.radians(0.3), 2), (0.05, -0.05, 0.0))
    assert np.degrees(bp.bias) == pytest.approx(np.degrees(true_bias), abs=0.1)


def test_zero_until_enough_still_samples_and_moving_samples_ignored():
    bp = BalancePoint(MODEL, min_samples=250)
    for _ in range(249):
        bp.update((0.05, 0.05), (0.0, 0.0, 0.0))
    assert np.all(bp.bias == 0.0)
    for _ in range(500):            # tipping: not at the balance point
        bp.update((0.3, 0.3), (0.0, 1.0, 0.0))
    bp.update((0.05, 0.05), (0.0, 0.0, 0.0))
    assert bp.bias[0] == pytest.approx(0.05, abs=1e-9)
    bp.update((math.nan, 0.0), (0.0, 0.0, 0.0))     # bad sample: ignored
    assert np.all(np.isfinite(bp.bias))


def test_an_implausible_bias_is_limited():
    bp = BalancePoint(MODEL, limit=math.radians(6.0), min_samples=1)
    bp.update((math.radians(20.0), MODEL[1]), (0.0, 0.0, 0.0))
    assert math.degrees(float(np.hypot(*bp.bias))) == pytest.approx(6.0)


def test_low_gravity_averages_over_the_slower_sway():
    """At 0.113 m/s^2 (9.3x slower balance) the mean runs over ~4.7 s and needs ~2300 samples."""
    bp = BalancePoint.for_gravity(MODEL, 0.113)
    earth = BalancePoint.for_gravity(MODEL, 0.0)       # 0: measured gravity, 1 g time scale
    assert earth.alpha == pytest.approx(1.0 / 250) and earth.min_samples == 250
    assert bp.alpha == pytest.approx(earth.alpha / math.sqrt(9.81 / 0.113))
    assert bp.min_samples == int(250 * math.sqrt(9.81 / 0.113))
    for _ in range(bp.min_samples - 1):
        bp.update(np.array(MODEL) + 0.01, (0.0, 0.0, 0.0))
    assert np.all(bp.bias == 0.0)
    bp.update((0.0, 0.0), (0.0, 0.05, 0.0))     # 0.05 rad/s: moving at low g (still below 0.2 / 9.3)
    assert np.all(bp.bias == 0.0)


def test_observer_source_uses_the_balance_offset_estimate():
    """Source 'observer': bias = the estimator's balance offset less the model lean (at once, no mean)."""
    bp = BalancePoint.for_gravity(MODEL, 0.113, source="observer")
    assert np.all(bp.bias == 0.0)                                  # nothing observed yet
    bp.observe_offset((math.radians(2.0), MODEL[1] + math.radians(1.0)))
    assert np.degrees(bp.bias) == pytest.approx([2.0, 1.0])
    bp.observe_offset((math.nan, 0.0))                              # ignored
    assert np.degrees(bp.bias) == pytest.approx([2.0, 1.0])
    with pytest.raises(ValueError, match="source"):
        BalancePoint(MODEL, source="guess")


def test_observed_bias_takes_the_tilt_error_out_of_attitude_and_liftoff_velocity():
    """Flight/landing (attitude_bias_source: observer): an estimate tilted by a body-fixed error
    comes back to the true attitude; a velocity from the tilted stance kinematics comes back too."""
    from leap_control.control_common import quaternion_from_lean, rotation_matrix
    from leap_control.jump_planner import ObservedBias
    error = np.radians([2.0, 3.0])                       # 0.6 mg at 0.113 m/s^2 is ~3 deg
    r_true = rotation_matrix(quaternion_from_lean(0.1, -0.35, yaw=0.4))
    r_est = r_true @ rotation_matrix(quaternion_from_lean(*error))
    bias = ObservedBias(MODEL)
    assert np.allclose(bias.correct(r_est), r_est)        # nothing observed: unchanged
    bias.observe(np.array(MODEL) + error)
    assert np.allclose(bias.correct(r_est), r_true, atol=1e-12)
    v_body = np.array([0.1, 0.0, 1.8])
    v = bias.correct_world_vector(r_est, r_est @ v_body)
    assert np.allclose(v, r_true @ v_body, atol=1e-12)
    assert math.degrees(math.acos((r_est @ v_body) @ v / 1.8027 ** 2)) > 2.0   # it was that far off
