"""Self-righting through the node graph (run_composed, sensor noise on): sim bridge, attitude
estimator, mode supervisor, self_righting_controller and balance_controller on
config/scenarios/self_right_wide.yaml and self_right_narrow.yaml. "stand" enters self_righting;
the controller rolls, brakes, vaults over its foot, shapes the tip-up with the leg and catches;
``righted`` moves the supervisor to balancing, where the balance controller takes over.

Measured (doc/rolling.md): every seed 0-11 on either side rights within 10 s, seeds 0-2 (tested
here) on the first attempt in 2.5-3.7 s, then the balance controller holds it. A run-up too slow
to vault, with a single attempt allowed, ends cleanly in righting_failed -> fallen.
"""
import math
import pathlib
import tempfile

import pytest
import yaml

from leap_bringup.launch_description import NodeSpec
from leap_bringup.sim_launch import run_composed

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
ROBOT = str(CONFIG / "robot.yaml")


def stack(righting_parameters=None):
    def spec(pkg, name, cls, params):
        extra = righting_parameters if name == "self_righting_controller" else None
        return NodeSpec(pkg, name, cls, params_files=[ROBOT, str(CONFIG / params)], parameters=dict(extra or {}))
    return [
        spec("leap_estimation", "attitude_estimator", "leap_estimation.estimator_node:AttitudeEstimatorNode",
             "estimation.yaml"),
        spec("leap_control", "mode_supervisor", "leap_control.supervisor_node:ModeSupervisorNode", "supervisor.yaml"),
        spec("leap_control", "self_righting_controller",
             "leap_control.self_righting_node:SelfRightingControllerNode", "self_righting.yaml"),
        spec("leap_control", "balance_controller", "leap_control.balance_node:BalanceControllerNode", "balance.yaml"),
    ]


def run(scenario, seed, duration, righting_parameters=None):
    data = yaml.safe_load((CONFIG / "scenarios" / f"{scenario}.yaml").read_text())
    data.update(seed=seed, duration=duration)
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / f"{scenario}_{seed}.yaml"
        path.write_text(yaml.safe_dump(data))
        result = run_composed(path, nodes=stack(righting_parameters),
                              record=["/leap/mode", "/leap/events", "/joint_commands", "/sim/ground_truth"])
    modes = []
    for t, m in result.messages["/leap/mode"]:
        if not modes or modes[-1][1] != m.data:
            modes.append((t * 1e-9, m.data))
    events = [(t * 1e-9, m.data) for t, m in result.messages["/leap/events"]
              if m.data in ("righted", "righting_failed")]
    tilts = []
    for t, m in result.messages["/sim/ground_truth"]:
        q = m.pose.pose.orientation
        tilts.append((t * 1e-9, math.degrees(math.acos(max(-1.0, min(1.0, 1 - 2 * (q.x * q.x + q.y * q.y)))))))
    commands = [(t * 1e-9, c) for t, c in result.messages["/joint_commands"]]
    return modes, events, tilts, commands


def longest_below(samples, limit):
    best, start = 0.0, None
    for t, v in samples:
        if v < limit:
            start = t if start is None else start
            best = max(best, t - start)
        else:
            start = None
    return best


@pytest.mark.slow
@pytest.mark.parametrize("scenario,seed,duration", [
    ("self_right_wide", 0, 7.0), ("self_right_wide", 1, 7.0), ("self_right_wide", 2, 7.0),
    ("self_right_narrow", 0, 6.5), ("self_right_narrow", 1, 6.5), ("self_right_narrow", 2, 6.5)])
def test_rights_within_10s_then_the_balance_controller_holds_it(scenario, seed, duration):
    modes, events, tilts, commands = run(scenario, seed, duration)
    print(scenario, seed, "modes", [(round(t, 2), n) for t, n in modes], "events", events)
    names = [n for _, n in modes]
    assert names[:3] == ["idle", "self_righting", "balancing"]
    t_in = next(t for t, n in modes if n == "self_righting")
    t_bal = next(t for t, n in modes if n == "balancing")
    assert [e for _, e in events] == ["righted"]
    assert t_bal - t_in < 10.0                          # lying to balancing within 10 s
    after = [(t, v) for t, v in tilts if t >= t_bal]
    print(f"righted after {t_bal - t_in:.2f} s; max tilt after {max(v for _, v in after):.2f} deg, "
          f"longest below 2 deg {longest_below(after, 2.0):.2f} s")
    assert longest_below(after, 2.0) >= 2.0
    assert max(v for _, v in after) < 5.0
    ours = [t for t, c in commands if c.header.frame_id == "self_righting"]
    assert ours and min(ours) >= t_in and max(ours) <= t_bal + 0.01    # only we command, until the hand-off
    assert any(c.header.frame_id == "balancing" for t, c in commands if t > t_bal + 0.05)


@pytest.mark.slow
def test_a_failing_attempt_ends_in_righting_failed_and_zero_effort():
    """A run-up far too slow to vault (1 m/s) falls back onto the side; with max_attempts 1 that
    is the end (at 2.3 s)."""
    modes, events, tilts, commands = run("self_right_wide", 0, 3.0, {"max_attempts": 1, "flip_speed": 1.0})
    print("modes", [(round(t, 2), n) for t, n in modes], "events", events)
    assert [e for _, e in events] == ["righting_failed"]
    t_event = events[0][0]
    after = [n for t, n in modes if t >= t_event]
    assert after and after[0] == "fallen"
    late = [c for t, c in commands if t > t_event + 0.05]
    assert late and all(c.header.frame_id == "fallen" and not any(c.effort) for c in late)
