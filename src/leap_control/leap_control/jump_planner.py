"""Jump planner: a landing point (or a liftoff velocity) -> a liftoff velocity and lean, or a
refusal with the reason.

Model. The leg pushes the body (mass ``m_b = m - m_leg``) along the leg axis with at most
``F_max`` over the push stroke ``s``; the foot (rack + foot, ``m_leg``) is then picked up, so the
whole-robot CoM leaves with ``m_b/m`` of the body's leg speed:

    v_max(lean) = (m_b/m) sqrt(2 s (efficiency F_max - f - m_b g cos lean) / (m_b + m_r))

(``m_r``: the leg motor's rotor inertia seen at the rack, ``f``: the rack's friction).

The liftoff velocity is along the leg (the wheels hold the lean during the push), so its angle
from vertical is the lean. In flight the CoM is ballistic; the leg is aimed along the velocity,
so at touchdown the foot is ``L_land`` ahead of the CoM along the velocity direction. The plan
searches the lean in ``[0, max_lean]`` toward the goal's bearing and, for each, the speed whose
foot touchdown (on the descending branch, after apex) is at the goal's distance; it keeps the
lean needing the least speed.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from leap_control.control_common import quaternion_from_lean, rotation_matrix


@dataclass
class LaunchLimits:
    """What the leg and balance controller can do (from robot.yaml and jump_controller params)."""
    mass: float              # kg, whole robot
    leg_mass: float          # kg, rack + foot (left on the ground during the push)
    force_limit: float       # N along the leg
    push_stroke: float       # m of leg travel used for the push
    efficiency: float        # fraction of force_limit the plan may count on
    max_lean: float          # rad from vertical
    com_at_liftoff: float    # m, foot -> CoM with the leg at the end of the push
    com_at_touchdown: float  # m, foot -> CoM with the leg at the landing extension
    force_margin: float = 1.0    # the thrust's profile uses at most this share of the force limit ...
    com_height: object = None    # ... so a slow jump ends its push early: callable ext -> foot-CoM (m)
    min_stroke: float = 0.06     # m: the thrust's shortest push
    rotor_mass: float = 0.0      # kg: leg motor rotor inertia seen at the rack (J / r^2)
    friction: float = 0.0        # N: rack Coulomb friction

    def push_accel(self, share, lean, gravity):
        """Leg acceleration (m/s^2) from ``share`` of the force limit at this lean."""
        m_b = self.mass - self.leg_mass
        net = share * self.force_limit - self.friction - m_b * gravity * math.cos(lean)
        return net / (m_b + self.rotor_mass)

    def liftoff_com(self, speed, lean, gravity):
        """Foot -> CoM distance at liftoff: the thrust stops its push where ``speed`` is reached."""
        if self.com_height is None:
            return self.com_at_liftoff
        usable = self.push_accel(self.force_margin, lean, gravity)
        v_leg = speed / self.momentum_ratio
        stroke = self.push_stroke
        if usable > 0:
            stroke = min(stroke, max(self.min_stroke, v_leg * v_leg / (2 * usable)))
        return self.com_height(stroke)

    @property
    def momentum_ratio(self):
        return (self.mass - self.leg_mass) / self.mass

    def max_speed(self, lean, gravity):
        """Largest whole-robot CoM liftoff speed (m/s) at this lean and gravity."""
        accel = self.push_accel(self.efficiency, lean, gravity)
        if accel <= 0:
            return 0.0
        return self.momentum_ratio * math.sqrt(2.0 * self.push_stroke * accel)


@dataclass
class JumpPlan:
    ok: bool
    reason: str = ""
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))   # world, m/s (CoM)
    lean: float = 0.0                 # rad from vertical
    lean_world: tuple = (0.0, 0.0)    # /leap/lean_setpoint (x, y), rad
    apex_rise: float = 0.0            # m, CoM above its liftoff height
    flight_time: float = 0.0          # s, liftoff to foot touchdown
    touchdown: np.ndarray = field(default_factory=lambda: np.zeros(3))  # predicted foot point

    def describe(self):
        if not self.ok:
            return self.reason
        v = self.velocity
        return (f"liftoff ({v[0]:.2f}, {v[1]:.2f}, {v[2]:.2f}) m/s, lean {math.degrees(self.lean):.1f} deg, "
                f"apex +{self.apex_rise:.2f} m, flight {self.flight_time:.2f} s")


def lean_setpoint(direction):
    """World-aligned lean angles (x, y) that point body z along ``direction`` (control_common
    convention: lean_y > 0 tips the top toward +x, lean_x > 0 toward -y)."""
    u = np.asarray(direction, float) / np.linalg.norm(direction)
    return math.atan2(-u[1], u[2]), math.atan2(u[0], u[2])


def foot_touchdown(start_foot, velocity, gravity, limits, ground_z):
    """(time, foot point) when the foot, aimed along the velocity, reaches ``ground_z`` after apex;
    None if it never does (the goal is above the reachable descending branch)."""
    vx, vy, vz = (float(c) for c in velocity)
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    x0, y0, z0 = (float(c) for c in start_foot)
    lean = math.acos(max(-1.0, min(1.0, vz / speed)))
    a, b = limits.liftoff_com(speed, lean, gravity) / speed, limits.com_at_touchdown
    t_apex = vz / gravity

    def foot(t):
        wz = vz - gravity * t
        norm = math.sqrt(vx * vx + vy * vy + wz * wz)
        if norm < 1e-9:     # at the apex of a vertical jump: the leg hangs straight down
            return (x0, y0, z0 + vz * (a + t) - 0.5 * gravity * t * t - b)
        k = b / norm
        return (x0 + vx * (a + t + k), y0 + vy * (a + t + k),
                z0 + vz * (a + t) - 0.5 * gravity * t * t + k * wz)

    above = foot(t_apex)[2] - ground_z
    if above < 0:
        return None
    hi = t_apex + max(t_apex, 1e-3)
    below = foot(hi)[2] - ground_z
    while below > 0:
        hi = t_apex + 2.0 * (hi - t_apex)
        below = foot(hi)[2] - ground_z
    t = bracketed_root(lambda t: foot(t)[2] - ground_z, t_apex, hi, above, below, xtol=1e-9 * max(1.0, hi))
    return t, np.array(foot(t))


def bracketed_root(f, lo, hi, f_lo, f_hi, xtol, max_iter=100):
    """A root of ``f`` in [lo, hi] where f(lo) >= 0 >= f(hi) (either sign order works), by the
    Illinois variant of false position: bisection's guarantee, ~6-10 evaluations instead of
    40-50 (the planner runs in the control loop's thread: 0.9 s per plan with bisection).
    Returns the end of the final bracket on the ``f_hi`` side (f <= 0 there, as bisection's
    ``hi``)."""
    side = 0
    for _ in range(max_iter):
        if hi - lo <= xtol or f_hi == 0:
            break
        denom = f_lo - f_hi
        mid = 0.5 * (lo + hi) if denom == 0 else hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not lo < mid < hi:
            mid = 0.5 * (lo + hi)
        f_mid = f(mid)
        if (f_mid > 0) == (f_lo > 0):
            lo, f_lo = mid, f_mid
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = mid, f_mid
            if side == 1:
                f_lo *= 0.5
            side = 1
    return hi


class JumpPlanner:
    """Plans jumps for one robot; ``gravity`` may change (scenarios set it)."""

    def __init__(self, limits, gravity=9.81):
        if not (gravity > 0 and math.isfinite(gravity)):
            raise ValueError(f"jump planner: gravity must be > 0 m/s^2, got {gravity!r}")
        self.limits, self.gravity = limits, float(gravity)

    # --- a given liftoff velocity --------------------------------------------------------------
    def plan_velocity(self, velocity, start_foot=(0.0, 0.0, 0.0)):
        v = np.asarray(velocity, float)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            return JumpPlan(False, f"jump velocity {velocity!r} is not 3 finite numbers")
        speed = float(np.linalg.norm(v))
        if speed < 1e-3 or v[2] <= 0:
            return JumpPlan(False, f"jump velocity ({v[0]:.2f}, {v[1]:.2f}, {v[2]:.2f}) m/s does not point upward")
        lean = math.acos(v[2] / speed)
        if lean > self.limits.max_lean + 1e-9:
            return JumpPlan(False, f"lean {math.degrees(lean):.1f} deg beyond the "
                                   f"{math.degrees(self.limits.max_lean):.1f} deg limit")
        v_max = self.limits.max_speed(lean, self.gravity)
        if speed > v_max:
            return JumpPlan(False, f"too fast: {speed:.2f} m/s asked, the leg gives at most "
                                   f"{v_max:.2f} m/s at {math.degrees(lean):.1f} deg lean")
        return self._accepted(v, start_foot, ground_z=float(np.asarray(start_foot, float)[2]))

    # --- a landing point -----------------------------------------------------------------------
    def plan_goal(self, goal, start_foot=(0.0, 0.0, 0.0)):
        goal, start = np.asarray(goal, float), np.asarray(start_foot, float)
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            return JumpPlan(False, f"jump goal {goal!r} is not 3 finite numbers")
        offset = goal - start
        distance = float(math.hypot(offset[0], offset[1]))
        bearing = math.atan2(offset[1], offset[0]) if distance > 1e-6 else 0.0
        best, tried = None, set()
        coarse = [self.limits.max_lean * k / 20 for k in range(21)]
        for lean in coarse:
            best = self._better(best, lean, bearing, distance, start, goal[2])
            tried.add(lean)
        if best is not None:   # refine around the best coarse lean (each lean once: at a limit
            step = self.limits.max_lean / 20          # the clamped candidates repeat)
            for k in range(-10, 11):
                lean = min(self.limits.max_lean, max(0.0, best[0] + step * k / 10))
                if lean not in tried:
                    tried.add(lean)
                    best = self._better(best, lean, bearing, distance, start, goal[2])
        if best is None:
            return JumpPlan(False, f"goal {distance:.2f} m away needs a lean beyond the "
                                   f"{math.degrees(self.limits.max_lean):.1f} deg limit")
        lean, speed = best
        v_max = self.limits.max_speed(lean, self.gravity)
        if speed > v_max:
            return JumpPlan(False, f"too far: goal {distance:.2f} m away, {offset[2]:+.2f} m up needs "
                                   f"{speed:.2f} m/s liftoff, the leg gives at most {v_max:.2f} m/s")
        return self._accepted(self._velocity(lean, bearing, speed), start, goal[2])

    def _better(self, best, lean, bearing, distance, start, ground_z):
        speed = self._speed_for(lean, bearing, distance, start, ground_z)
        if speed is not None and (best is None or speed < best[1] - 1e-9):
            return (lean, speed)
        return best

    def _velocity(self, lean, bearing, speed):
        return speed * np.array([math.sin(lean) * math.cos(bearing),
                                 math.sin(lean) * math.sin(bearing), math.cos(lean)])

    def _distance(self, lean, bearing, speed, start, ground_z):
        hit = foot_touchdown(start, self._velocity(lean, bearing, speed), self.gravity, self.limits, ground_z)
        if hit is None:
            return None
        return math.hypot(hit[1][0] - start[0], hit[1][1] - start[1])

    def _speed_for(self, lean, bearing, distance, start, ground_z, v_cap=60.0):
        """Liftoff speed whose foot touchdown is ``distance`` away at this lean; None if none."""
        lo, hi = 0.05, v_cap
        d_hi = self._distance(lean, bearing, hi, start, ground_z)
        if d_hi is None or d_hi < distance:
            return None

        def short_by(speed):     # > 0: lands short of the goal (or never comes down to it)
            d = self._distance(lean, bearing, speed, start, ground_z)
            return math.inf if d is None else distance - d
        f_lo = short_by(lo)
        if f_lo <= 0:       # distance is not monotonic in speed near 0 (a slow hop at a lean lands
            f_lo = math.inf  # ahead): like bisection, take lo as "short" and bisect until one is
        hi = bracketed_root(short_by, lo, hi, f_lo, distance - d_hi, xtol=1e-9 * v_cap)
        return hi if abs(self._distance(lean, bearing, hi, start, ground_z) - distance) < 0.01 + 0.002 * distance else None

    def _accepted(self, v, start, ground_z):
        speed = float(np.linalg.norm(v))
        lean = math.acos(v[2] / speed)
        hit = foot_touchdown(start, v, self.gravity, self.limits, ground_z)
        t, point = hit if hit is not None else (2 * v[2] / self.gravity, np.asarray(start, float))
        return JumpPlan(True, "", v.copy(), lean, lean_setpoint(v), v[2] ** 2 / (2 * self.gravity), t, point)


class GravityMeter:
    """Gravity for the jump: the ``gravity`` parameter if > 0, else the mean specific force the
    IMU reads while the robot stands (balancing/leaning: at rest it reads g)."""

    def __init__(self, fixed=0.0, time_constant=0.5, rate=500.0):
        if not (math.isfinite(fixed) and fixed >= 0):
            raise ValueError(f"gravity must be >= 0 m/s^2 (0: measure it), got {fixed!r}")
        self.fixed, self.alpha = float(fixed), 1.0 / (time_constant * rate)
        self.estimate, self.samples = None, 0

    def update(self, accel):
        """One specific-force sample (x, y, z); non-finite or malformed samples are ignored.
        Plain floats: it runs on every /imu/data sample in three nodes."""
        try:
            a = tuple(float(v) for v in accel)
        except (TypeError, ValueError):
            return
        if len(a) != 3 or not all(math.isfinite(v) for v in a):
            return
        # low-pass the vector, then its norm: the noise averages out instead of adding its power
        e, k = self.estimate, self.alpha
        self.estimate = a if e is None else (e[0] + k * (a[0] - e[0]), e[1] + k * (a[1] - e[1]),
                                             e[2] + k * (a[2] - e[2]))
        self.samples += 1

    @property
    def value(self):
        if self.fixed > 0:
            return self.fixed
        if self.estimate is None or self.samples < 50:
            return 9.81
        return math.sqrt(sum(v * v for v in self.estimate))


class BalancePoint:
    """The attitude estimate's static tilt error, from where the robot balances.

    Standing still in ``balancing``, the CoM is over the foot, so the true lean is the model's
    balance offset (``model_lean``, body x/y); the mean estimated lean differs from it by the
    estimator's bias (an uncalibrated accelerometer bias or mounting tilt gives ~1-3.5 deg in the
    simulator, the same at rest and through the lean). The balance controller leans the estimated
    attitude to the setpoint, so a jump would leave that much off its planned direction; the jump
    controller adds ``bias`` to the lean setpoint and takes it out of the attitude it uses.
    """

    def __init__(self, model_lean, time_constant=0.5, rate=500.0, still_rate=0.2, min_samples=250,
                 limit=math.radians(6.0), source="mean_lean"):
        if source not in self.SOURCES:
            raise ValueError(f"balance point source must be one of {', '.join(self.SOURCES)}, got {source!r}")
        self.model_lean = np.asarray(model_lean, float)
        self.alpha, self.still_rate, self.min_samples = 1.0 / (time_constant * rate), still_rate, min_samples
        self.limit, self.source = limit, source
        self.mean, self.samples = None, 0
        self.observed = None      # latest balance-offset observer estimate (body x, y; rad)

    # mean_lean: the mean still estimated lean; observer: the estimator's balance-offset observer
    # (/leap/balance_offset: the estimated lean at which the wheel momentum stays constant). At
    # 0.113 m/s^2 the robot sways 9x slower and is held up to 2 deg off its balance point for
    # seconds, so the mean lean missed the estimate's error by up to 2 deg; the observer, which
    # sees the momentum that holding it off costs, matched it within 0.3 deg (seeds 1, 2).
    SOURCES = ("mean_lean", "observer")

    def observe_offset(self, offset):
        """The estimator's balance offset (body x, y; rad) while balancing; non-finite ignored."""
        o = np.asarray(offset, float)
        if o.shape == (2,) and np.all(np.isfinite(o)):
            self.observed = o

    @classmethod
    def for_gravity(cls, model_lean, gravity, source="mean_lean"):
        """Time constant, stillness rate and samples scaled with the balance's time scale,
        ``sqrt(9.81 / g)`` (g <= 0: measured, 1 g assumed): at 0.113 m/s^2 the robot balances 9x
        slower and a 0.5 s mean would be a snapshot of its slow sway (measured: 1-2 deg off)."""
        scale = math.sqrt(9.81 / gravity) if gravity > 0 else 1.0
        return cls(model_lean, time_constant=0.5 * scale, still_rate=0.2 / scale, min_samples=int(250 * scale),
                   source=source)

    def update(self, lean, gyro):
        """One balancing sample: estimated lean (body x, y; rad) and body rates (rad/s)."""
        lean, gyro = np.asarray(lean, float), np.asarray(gyro, float)
        if not (np.all(np.isfinite(lean)) and np.all(np.isfinite(gyro))) or math.hypot(gyro[0], gyro[1]) > self.still_rate:
            return
        self.mean = lean.copy() if self.mean is None else self.mean + self.alpha * (lean - self.mean)
        self.samples += 1

    @property
    def bias(self):
        """Estimated minus true lean (body x, y; rad), zero until enough still samples; at most ``limit``."""
        if self.source == "observer":
            if self.observed is None:
                return np.zeros(2)
            b = self.observed - self.model_lean
        elif self.mean is None or self.samples < self.min_samples:
            return np.zeros(2)
        else:
            b = self.mean - self.model_lean
        norm = float(np.hypot(*b))
        return b if norm <= self.limit else b * (self.limit / norm)


def corrected_attitude(rotation, bias):
    """The estimated attitude (world <- body matrix) with a body-fixed tilt error ``bias`` (lean
    about body x, y; rad: BalancePoint.bias) taken out."""
    if not np.any(bias):
        return rotation
    return np.asarray(rotation, float) @ rotation_matrix(quaternion_from_lean(bias[0], bias[1])).T


class ObservedBias:
    """The attitude estimate's static tilt error from the estimator's balance-offset observer, for
    the flight and landing nodes (``attitude_bias_source: observer``): learnt while balancing, then
    taken out of the attitude they aim with and, as a world rotation at liftoff, out of the
    estimated liftoff velocity (the stance kinematics ran in the same tilted frame)."""

    def __init__(self, model_lean):
        self.point = BalancePoint(model_lean, source="observer")

    def observe(self, offset):
        self.point.observe_offset(offset)

    def correct(self, rotation):
        return corrected_attitude(rotation, self.point.bias)

    def correct_world_vector(self, rotation, vector):
        """``vector`` (world, from the estimate with attitude ``rotation``) in the corrected world."""
        r = np.asarray(rotation, float)
        return self.correct(r) @ r.T @ np.asarray(vector, float)
