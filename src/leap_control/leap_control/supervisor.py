"""The mode supervisor's logic: an explicit transition table with guards (no middleware, time
passed in). ``supervisor_node.py`` feeds it /leap/mode_request, /leap/events, /leap/estop and the
tilt from /imu/data, and publishes the mode.

Triggers are strings: ``req:<request>`` (roll, stand, balance, jump, lie_down, stop),
``ev:<event>`` (lean_reached, liftoff, touchdown, landed_upright, landed_down, righted,
righting_failed, jump_planned, jump_refused), and internal ones: ``tilt_limit`` (tilt above the
mode's limit for ``fall_dwell``), ``tipped_over`` (tilt past ``lying_tilt`` during a requested
lie-down), ``attitude_lost`` (no /imu/data for ``imu_timeout`` in a tilt-guarded mode) and
``timeout`` (a mode's time limit). The estop is handled outside the table: ``estop true`` moves
every mode to ``estop`` and latches; only ``estop false`` followed by a request leaves it (the
request is then taken as from ``idle``). The full table is in doc/modes.md and in ``TABLE``.
"""
from dataclasses import dataclass, field
import math

from leap_control.modes import Mode, Request

M = Mode


@dataclass(frozen=True)
class Row:
    to: Mode                 # target mode (may equal the source: accepted, no change)
    guards: tuple = ()       # names of SupervisorState guards that must all hold
    action: str = ""         # "arm_lie_down" / "cancel_lie_down": a requested lie-down (balancing)


def _rows(*rows):
    return tuple(rows)


_GET_UP = _rows(Row(M.SELF_RIGHTING, ("lying",)), Row(M.BALANCING, ("upright",)))
_LIE_DOWN = _rows(Row(M.BALANCING, (), "arm_lie_down"))

#: (from_mode, trigger) -> rows tried in order; the first whose guards all hold fires.
TABLE = {
    (M.IDLE, "req:roll"): _rows(Row(M.ROLLING, ("lying",))),
    (M.IDLE, "req:stand"): _GET_UP,
    (M.IDLE, "req:balance"): _GET_UP,
    (M.IDLE, "req:stop"): _rows(Row(M.IDLE)),

    (M.ROLLING, "req:stand"): _rows(Row(M.SELF_RIGHTING, ("dwell",))),
    (M.ROLLING, "req:balance"): _rows(Row(M.SELF_RIGHTING, ("dwell",))),
    (M.ROLLING, "req:roll"): _rows(Row(M.ROLLING)),
    (M.ROLLING, "req:lie_down"): _rows(Row(M.ROLLING)),
    (M.ROLLING, "req:stop"): _rows(Row(M.IDLE)),

    (M.SELF_RIGHTING, "ev:righted"): _rows(Row(M.BALANCING)),
    (M.SELF_RIGHTING, "ev:righting_failed"): _rows(Row(M.FALLEN)),
    (M.SELF_RIGHTING, "req:roll"): _rows(Row(M.ROLLING, ("lying",))),
    (M.SELF_RIGHTING, "req:lie_down"): _rows(Row(M.ROLLING, ("lying",))),
    (M.SELF_RIGHTING, "req:stop"): _rows(Row(M.IDLE)),
    (M.SELF_RIGHTING, "timeout"): _rows(Row(M.FALLEN)),

    (M.BALANCING, "ev:jump_planned"): _rows(Row(M.LEANING)),
    (M.BALANCING, "req:jump"): _rows(Row(M.BALANCING)),
    (M.BALANCING, "req:balance"): _rows(Row(M.BALANCING, (), "cancel_lie_down")),
    (M.BALANCING, "req:stand"): _rows(Row(M.BALANCING, (), "cancel_lie_down")),
    (M.BALANCING, "req:roll"): _LIE_DOWN,
    (M.BALANCING, "req:lie_down"): _LIE_DOWN,
    (M.BALANCING, "req:stop"): _LIE_DOWN,
    (M.BALANCING, "tipped_over"): _rows(Row(M.ROLLING)),
    (M.BALANCING, "tilt_limit"): _rows(Row(M.FALLEN)),
    (M.BALANCING, "attitude_lost"): _rows(Row(M.FALLEN)),
    (M.BALANCING, "timeout"): _rows(Row(M.FALLEN)),        # lie-down that never tipped over

    (M.LEANING, "ev:lean_reached"): _rows(Row(M.THRUST)),
    (M.LEANING, "ev:jump_refused"): _rows(Row(M.BALANCING)),
    (M.LEANING, "req:stop"): _rows(Row(M.BALANCING)),
    (M.LEANING, "req:balance"): _rows(Row(M.BALANCING)),
    (M.LEANING, "tilt_limit"): _rows(Row(M.FALLEN)),
    (M.LEANING, "attitude_lost"): _rows(Row(M.FALLEN)),
    (M.LEANING, "timeout"): _rows(Row(M.BALANCING)),       # lean never reached

    (M.THRUST, "ev:liftoff"): _rows(Row(M.FLIGHT)),
    (M.THRUST, "timeout"): _rows(Row(M.FALLEN)),
    (M.FLIGHT, "ev:touchdown"): _rows(Row(M.LANDING)),
    (M.FLIGHT, "timeout"): _rows(Row(M.FALLEN)),
    (M.LANDING, "ev:landed_upright"): _rows(Row(M.BALANCING)),
    (M.LANDING, "ev:landed_down"): _rows(Row(M.ROLLING)),
    (M.LANDING, "timeout"): _rows(Row(M.FALLEN)),

    (M.FALLEN, "req:roll"): _rows(Row(M.ROLLING, ("lying",))),
    (M.FALLEN, "req:stand"): _GET_UP,
    (M.FALLEN, "req:balance"): _GET_UP,
    (M.FALLEN, "req:stop"): _rows(Row(M.IDLE)),
}

TILT_GUARDED = frozenset({M.BALANCING, M.LEANING})
TRIGGERS = frozenset(t for (_, t) in TABLE)


@dataclass
class SupervisorConfig:
    tilt_limit_balancing: float = math.radians(25.0)   # rad: beyond this for fall_dwell -> fallen
    tilt_limit_leaning: float = math.radians(40.0)
    fall_dwell: float = 0.05          # s the tilt must stay beyond the limit
    upright_tilt: float = math.radians(15.0)  # "upright" guard: tilt below this
    lying_tilt: float = math.radians(60.0)    # "lying" guard: tilt above this (hysteresis band between)
    min_dwell: float = 0.2            # s in a mode before a "dwell"-guarded request may leave it
    request_timeout: float = 1.0      # s a refused-by-guard request is kept and retried (counted
                                      # from the first attitude if it came before any)
    request_hold: float = 5.0         # s a request made before the first attitude waits for one
                                      # (as separate processes the first request can beat the
                                      # estimator's first sample); 0: no hold, request_timeout
                                      # counts from the request
    imu_timeout: float = 0.1          # s without attitude in balancing/leaning -> fallen
    timeouts: dict = field(default_factory=lambda: {
        "self_righting": 15.0, "leaning": 3.0, "thrust": 1.0, "flight": 0.0, "landing": 5.0,
        "lie_down": 3.0})           # s in the mode before its "timeout" row fires; 0 disables

    def validate(self):
        for name in ("tilt_limit_balancing", "tilt_limit_leaning", "fall_dwell", "upright_tilt",
                     "lying_tilt", "min_dwell", "request_timeout", "request_hold", "imu_timeout"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"supervisor parameter {name} must be a number >= 0, got {v!r}")
        if self.upright_tilt >= self.lying_tilt:
            raise ValueError("supervisor: upright_tilt must be below lying_tilt (hysteresis band)")
        for k, v in self.timeouts.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"supervisor timeout {k} must be a number >= 0, got {v!r}")
        return self


@dataclass
class Transition:
    t: float
    source: Mode
    target: Mode
    trigger: str


class ModeSupervisor:
    """The current mode and the rules that change it. Call ``on_request``, ``on_event``,
    ``on_estop``, ``on_attitude`` as inputs arrive and ``tick`` periodically; each returns the
    Transition it caused, or None (``last_reason`` then says why nothing happened)."""

    def __init__(self, config=None, t0=0.0):
        self.config = (config or SupervisorConfig()).validate()
        self.mode = M.IDLE
        self.entered_at = t0
        self.estop_latched = False     # True from estop true until estop false
        self.lie_down_pending = False
        self.tilt = None               # latest tilt (rad) and its time
        self.tilt_t = None
        self._over_since = None
        self.pending = None            # (trigger, t) of a request whose guards did not hold yet
        self.dropped = None            # why the last pending request was dropped (the node logs, clears)
        self.history = []
        self.last_reason = ""

    # --- guards ---------------------------------------------------------------------------
    def guard(self, name, t):
        c = self.config
        if name == "lying":
            return self.tilt is not None and self.tilt > c.lying_tilt
        if name == "upright":
            return self.tilt is not None and self.tilt < c.upright_tilt
        if name == "dwell":
            return t - self.entered_at >= c.min_dwell
        raise KeyError(f"unknown guard {name!r}")

    # --- inputs ---------------------------------------------------------------------------
    def on_request(self, text, t):
        try:
            request = Request.parse(text)
        except ValueError as exc:
            self.last_reason = str(exc)
            return None
        self.pending = None
        return self._request(f"req:{request.value}", t, retry=False)

    def on_event(self, text, t):
        name = str(text).split(":", 1)[0].strip()
        trigger = f"ev:{name}"
        if trigger not in TRIGGERS:
            self.last_reason = f"unknown event {text!r}"
            return None
        if self.mode is M.ESTOP:
            self.last_reason = f"event {name} ignored in estop"
            return None
        return self.fire(trigger, t)

    def on_estop(self, active, t):
        if active:
            self.estop_latched = True
            self.pending = None
            return self._enter(M.ESTOP, "estop", t)
        self.estop_latched = False
        self.last_reason = "estop released; send a mode request to leave estop"
        return None

    def on_attitude(self, tilt, t):
        if not math.isfinite(tilt):
            self.last_reason = f"non-finite tilt {tilt}"
            return None
        if self.pending is not None and self._awaiting_attitude():
            self.pending = (self.pending[0], t)      # its guards can be checked from now on
        self.tilt, self.tilt_t = tilt, t
        return self._tilt_guard(tilt, t) or self._retry(t)

    def tick(self, t):
        c = self.config
        if self.mode in TILT_GUARDED:
            last = self.tilt_t if self.tilt_t is not None else self.entered_at
            if t - max(last, self.entered_at) > c.imu_timeout:
                return self.fire("attitude_lost", t)
        key = "lie_down" if (self.mode is M.BALANCING and self.lie_down_pending) else self.mode.value
        limit = c.timeouts.get(key, 0.0)
        if limit > 0 and t - self.entered_at > limit:
            return self.fire("timeout", t)
        return self._retry(t)

    # --- the table ------------------------------------------------------------------------
    def fire(self, trigger, t, source=None):
        """Apply the first row of (mode, trigger) whose guards hold."""
        source = source or self.mode
        rows = TABLE.get((source, trigger))
        if not rows:
            self.last_reason = f"{trigger} not allowed in {self.mode.value}"
            return None
        for row in rows:
            failed = [g for g in row.guards if not self.guard(g, t)]
            if not failed:
                if row.action:
                    self.lie_down_pending = row.action == "arm_lie_down"
                self.last_reason = f"{trigger} accepted in {self.mode.value}"
                return self._enter(row.to, trigger, t)
        self.last_reason = f"{trigger} in {self.mode.value}: guard(s) {failed} do not hold (tilt={self.tilt})"
        return None

    def _request(self, trigger, t, retry):
        if self.mode is M.ESTOP:
            if self.estop_latched:
                self.last_reason = f"{trigger} refused: estop is latched (publish /leap/estop false first)"
                return None
            result = self.fire(trigger, t, source=M.IDLE)
        else:
            result = self.fire(trigger, t)
        guarded = "guard" in self.last_reason
        if result is None and guarded and not retry:
            self.pending = (trigger, t)
            if self._awaiting_attitude():
                self.last_reason = (f"{trigger} held until the first attitude "
                                    f"(at most {self.config.request_hold:g} s)")
        return result

    def _awaiting_attitude(self):
        """A request is held, not retried, while no attitude has come (its guards need the tilt)."""
        return self.tilt_t is None and self.config.request_hold > 0

    def _retry(self, t):
        if self.pending is None:
            return None
        trigger, t_req = self.pending
        waiting = self._awaiting_attitude()
        limit = self.config.request_hold if waiting else self.config.request_timeout
        if t - t_req > limit:
            self.pending = None
            self.last_reason = self.dropped = (
                f"{trigger} dropped: no attitude within {limit:g} s" if waiting else
                f"{trigger} dropped: guards did not hold within {limit} s")
            return None
        if waiting:
            return None
        before = self.mode
        result = self._request(trigger, t, retry=True)
        if result is not None or self.mode is not before or "guard" not in self.last_reason:
            self.pending = None
        return result

    def _tilt_guard(self, tilt, t):
        c = self.config
        if self.mode not in TILT_GUARDED:
            self._over_since = None
            return None
        if self.lie_down_pending:
            return self.fire("tipped_over", t) if tilt > c.lying_tilt else None
        limit = c.tilt_limit_leaning if self.mode is M.LEANING else c.tilt_limit_balancing
        if tilt <= limit:
            self._over_since = None
            return None
        if self._over_since is None:
            self._over_since = t
        return self.fire("tilt_limit", t) if t - self._over_since >= c.fall_dwell else None

    def _enter(self, target, trigger, t):
        if target is self.mode:
            return None
        tr = Transition(t, self.mode, target, trigger)
        self.history.append(tr)
        self.mode, self.entered_at = target, t
        self._over_since = None
        self.lie_down_pending = False
        return tr
