"""The supervisor's transition table, row by row, and the transitions that must not happen."""
import math

import pytest

from leap_control.modes import Mode as M
from leap_control.supervisor import TABLE, ModeSupervisor, SupervisorConfig

UP, LYING, BAND = math.radians(3), math.radians(85), math.radians(35)

# (source, trigger, tilt, expected target) -- written out by hand, independent of TABLE
EXPECTED = [
    (M.IDLE, "req:roll", LYING, M.ROLLING),
    (M.IDLE, "req:stand", LYING, M.SELF_RIGHTING),
    (M.IDLE, "req:stand", UP, M.BALANCING),
    (M.IDLE, "req:balance", UP, M.BALANCING),
    (M.IDLE, "req:balance", LYING, M.SELF_RIGHTING),
    (M.IDLE, "req:stop", UP, M.IDLE),
    (M.ROLLING, "req:stand", LYING, M.SELF_RIGHTING),
    (M.ROLLING, "req:balance", LYING, M.SELF_RIGHTING),
    (M.ROLLING, "req:roll", LYING, M.ROLLING),
    (M.ROLLING, "req:lie_down", LYING, M.ROLLING),
    (M.ROLLING, "req:stop", LYING, M.IDLE),
    (M.SELF_RIGHTING, "ev:righted", UP, M.BALANCING),
    (M.SELF_RIGHTING, "ev:righting_failed", LYING, M.FALLEN),
    (M.SELF_RIGHTING, "req:roll", LYING, M.ROLLING),
    (M.SELF_RIGHTING, "req:lie_down", LYING, M.ROLLING),
    (M.SELF_RIGHTING, "req:stop", LYING, M.IDLE),
    (M.SELF_RIGHTING, "timeout", LYING, M.FALLEN),
    (M.BALANCING, "ev:jump_planned", UP, M.LEANING),
    (M.BALANCING, "req:jump", UP, M.BALANCING),
    (M.BALANCING, "req:balance", UP, M.BALANCING),
    (M.BALANCING, "req:stand", UP, M.BALANCING),
    (M.BALANCING, "req:roll", UP, M.BALANCING),        # arms the lie-down
    (M.BALANCING, "req:lie_down", UP, M.BALANCING),
    (M.BALANCING, "req:stop", UP, M.BALANCING),
    (M.BALANCING, "tipped_over", LYING, M.ROLLING),
    (M.BALANCING, "tilt_limit", BAND, M.FALLEN),
    (M.BALANCING, "attitude_lost", UP, M.FALLEN),
    (M.BALANCING, "timeout", BAND, M.FALLEN),           # armed lie-down that never tips over
    (M.LEANING, "ev:lean_reached", math.radians(20), M.THRUST),
    (M.LEANING, "ev:jump_refused", UP, M.BALANCING),
    (M.LEANING, "req:stop", UP, M.BALANCING),
    (M.LEANING, "req:balance", UP, M.BALANCING),
    (M.LEANING, "tilt_limit", math.radians(50), M.FALLEN),
    (M.LEANING, "attitude_lost", UP, M.FALLEN),
    (M.LEANING, "timeout", UP, M.BALANCING),
    (M.THRUST, "ev:liftoff", UP, M.FLIGHT),
    (M.THRUST, "timeout", UP, M.FALLEN),
    (M.FLIGHT, "ev:touchdown", UP, M.LANDING),
    (M.FLIGHT, "timeout", UP, M.FALLEN),
    (M.LANDING, "ev:landed_upright", UP, M.BALANCING),
    (M.LANDING, "ev:landed_down", LYING, M.ROLLING),
    (M.LANDING, "timeout", UP, M.FALLEN),
    (M.FALLEN, "req:roll", LYING, M.ROLLING),
    (M.FALLEN, "req:stand", LYING, M.SELF_RIGHTING),
    (M.FALLEN, "req:stand", UP, M.BALANCING),
    (M.FALLEN, "req:balance", LYING, M.SELF_RIGHTING),
    (M.FALLEN, "req:balance", UP, M.BALANCING),
    (M.FALLEN, "req:stop", LYING, M.IDLE),
]


def _in_mode(mode, tilt, t0=10.0, **cfg):
    config = SupervisorConfig(**cfg)
    config.timeouts["flight"] = 30.0
    sup = ModeSupervisor(config, t0=0.0)
    sup.mode, sup.entered_at = mode, t0
    sup.on_attitude(tilt, t0)
    return sup


def _apply(sup, trigger, tilt, t):
    """Produce ``trigger`` through the supervisor's public inputs, starting at time t."""
    kind, _, name = trigger.partition(":")
    if kind == "req":
        return sup.on_request(name, t)
    if kind == "ev":
        return sup.on_event(name + (": too far" if name == "jump_refused" else ""), t)
    if trigger == "tilt_limit":
        sup.on_attitude(tilt, t)
        return sup.on_attitude(tilt, t + sup.config.fall_dwell)
    if trigger == "tipped_over":
        sup.on_request("lie_down", t)
        return sup.on_attitude(tilt, t + 0.5)
    if trigger == "attitude_lost":
        return sup.tick(t + sup.config.imu_timeout + 0.01)
    if trigger == "timeout":
        if sup.mode is M.BALANCING:
            sup.on_request("lie_down", t)
            key = "lie_down"
        else:
            key = sup.mode.value
        for k in range(int(sup.config.timeouts[key] / 0.05) + 3):   # with attitude kept fresh
            sup.on_attitude(tilt, t + 0.05 * k)
        return sup.tick(t + sup.config.timeouts[key] + 0.1)
    raise AssertionError(trigger)


@pytest.mark.parametrize("source,trigger,tilt,target", EXPECTED,
                         ids=[f"{s.value}-{tr}-{round(math.degrees(ti))}deg" for s, tr, ti, _ in EXPECTED])
def test_transition_row(source, trigger, tilt, target):
    sup = _in_mode(source, tilt)
    _apply(sup, trigger, tilt, 10.5)
    assert sup.mode is target, sup.last_reason


def test_every_table_row_is_tested():
    assert {(s, tr) for s, tr, _, _ in EXPECTED} == set(TABLE)


@pytest.mark.parametrize("source,trigger,tilt", [
    (M.IDLE, "req:roll", UP),                  # roll needs it lying
    (M.IDLE, "req:balance", BAND),             # neither upright nor lying: hysteresis band
    (M.FALLEN, "req:stand", BAND),
    (M.IDLE, "ev:righted", UP),
    (M.IDLE, "req:jump", UP),
    (M.ROLLING, "ev:lean_reached", LYING),
    (M.BALANCING, "ev:lean_reached", UP),      # lean_reached only counts in leaning
    (M.BALANCING, "ev:liftoff", UP),
    (M.BALANCING, "ev:touchdown", UP),
    (M.LEANING, "ev:liftoff", UP),
    (M.THRUST, "req:roll", UP),                # mid-jump requests are ignored (estop still works)
    (M.THRUST, "req:stop", UP),
    (M.FLIGHT, "req:stand", UP),
    (M.FLIGHT, "ev:landed_upright", UP),
    (M.LANDING, "req:balance", UP),
    (M.SELF_RIGHTING, "req:roll", UP),         # roll when not lying
    (M.ROLLING, "tilt_limit", LYING),          # tilt guard only in balancing/leaning
    (M.LEANING, "tilt_limit", math.radians(30)),   # a 30 deg lean is within the leaning limit
    (M.SELF_RIGHTING, "attitude_lost", LYING),
    (M.FLIGHT, "timeout", UP),                 # flight timeout disabled by default
])
def test_must_not_happen(source, trigger, tilt):
    sup = _in_mode(source, tilt)
    if trigger == "timeout":
        sup.config.timeouts["flight"] = 0.0
        sup.tick(1000.0)
    else:
        _apply(sup, trigger, tilt, 10.5)
    assert sup.mode is source


def test_short_tilt_spike_does_not_fall():
    sup = _in_mode(M.BALANCING, UP)
    sup.on_attitude(math.radians(30), 11.0)
    sup.on_attitude(math.radians(30), 11.0 + 0.6 * sup.config.fall_dwell)
    sup.on_attitude(UP, 11.04)
    sup.on_attitude(math.radians(30), 11.05)
    assert sup.mode is M.BALANCING


def test_request_within_dwell_is_deferred_then_applied():
    sup = _in_mode(M.ROLLING, LYING, t0=10.0)
    assert sup.on_request("stand", 10.05) is None and sup.mode is M.ROLLING
    sup.on_attitude(LYING, 10.1)
    assert sup.mode is M.ROLLING
    tr = sup.on_attitude(LYING, 10.0 + sup.config.min_dwell + 0.002)
    assert tr is not None and sup.mode is M.SELF_RIGHTING


def test_request_before_first_attitude_waits_for_it_then_expires():
    """A request before any attitude is held (its guards cannot be checked) for up to
    ``request_hold``; its ``request_timeout`` then counts from the first attitude."""
    sup = ModeSupervisor(t0=0.0)
    assert sup.on_request("balance", 0.0) is None
    assert "held until the first attitude" in sup.last_reason
    sup.tick(3.0)                       # 3 s without attitude: still held (request_hold 5 s)
    sup.on_attitude(UP, 3.002)
    assert sup.mode is M.BALANCING
    sup = ModeSupervisor(t0=0.0)
    sup.on_request("balance", 0.0)
    sup.on_attitude(BAND, 2.0)          # first attitude: the 1 s request_timeout starts now
    sup.on_attitude(BAND, 2.9)
    assert sup.pending is not None
    sup.on_attitude(BAND, 3.1)          # expired
    sup.on_attitude(UP, 3.2)
    assert sup.mode is M.IDLE and sup.pending is None
    sup = ModeSupervisor(t0=0.0)
    sup.on_request("balance", 0.0)
    sup.tick(5.1)                       # no attitude within request_hold: dropped
    assert sup.pending is None and "no attitude within 5 s" in sup.last_reason
    sup.on_attitude(UP, 5.2)
    assert sup.mode is M.IDLE


def test_request_hold_zero_keeps_the_plain_request_timeout():
    sup = ModeSupervisor(SupervisorConfig(request_hold=0.0), t0=0.0)
    sup.on_request("balance", 0.0)
    sup.on_attitude(UP, 0.5)            # within request_timeout of the request
    assert sup.mode is M.BALANCING
    sup = ModeSupervisor(SupervisorConfig(request_hold=0.0), t0=0.0)
    sup.on_request("balance", 0.0)
    sup.on_attitude(UP, 1.1)            # too late: counted from the request
    assert sup.mode is M.IDLE


@pytest.mark.parametrize("mode", list(M))
def test_estop_from_every_mode_and_latch(mode):
    sup = _in_mode(mode, LYING)
    sup.on_estop(True, 11.0)
    assert sup.mode is M.ESTOP
    for req in ("roll", "stand", "stop"):
        sup.on_request(req, 11.1)
        assert sup.mode is M.ESTOP          # latched
    sup.on_event("righted", 11.2)
    assert sup.mode is M.ESTOP
    sup.on_estop(False, 11.3)
    assert sup.mode is M.ESTOP              # released, but needs a request
    sup.on_attitude(LYING, 11.35)
    sup.on_request("roll", 11.4)
    assert sup.mode is M.ROLLING


def test_estop_cleared_then_stop_goes_idle_and_balance_when_upright():
    sup = _in_mode(M.BALANCING, UP)
    sup.on_estop(True, 11.0)
    sup.on_estop(False, 11.1)
    sup.on_request("stop", 11.2)
    assert sup.mode is M.IDLE
    sup.on_estop(True, 12.0)
    sup.on_estop(False, 12.1)
    sup.on_request("balance", 12.2)
    assert sup.mode is M.BALANCING


def test_lie_down_cancelled_by_balance_request_then_tilt_is_a_fall():
    sup = _in_mode(M.BALANCING, UP)
    sup.on_request("lie_down", 11.0)
    assert sup.lie_down_pending
    sup.on_request("balance", 11.1)
    assert not sup.lie_down_pending
    _apply(sup, "tilt_limit", math.radians(30), 11.2)
    assert sup.mode is M.FALLEN


def test_bad_inputs_are_refused_with_a_reason():
    sup = _in_mode(M.IDLE, UP)
    assert sup.on_request("dance", 11.0) is None and "dance" in sup.last_reason
    assert sup.on_event("exploded", 11.0) is None and "exploded" in sup.last_reason
    assert sup.on_attitude(float("nan"), 11.0) is None and sup.mode is M.IDLE
    with pytest.raises(ValueError, match="hysteresis"):
        SupervisorConfig(upright_tilt=1.0, lying_tilt=0.5).validate()
    with pytest.raises(ValueError, match="fall_dwell"):
        SupervisorConfig(fall_dwell=float("nan")).validate()
