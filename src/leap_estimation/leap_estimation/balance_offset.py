"""Balance-offset observer (control_notes.md section 2.1, after Driessen et al. 2019): the lean
at which the robot is really balanced (CoM off the leg axis, IMU misalignment, ground slope).

Per axis i (x: roll about body x, y: pitch about body y) the model is dM/dt = sin(lean - delta),
d(delta)/dt = 0, with M (s) the normalised angular momentum about the foot, measured:

    e          = M - M_hat
    dM_hat/dt  = sin(lean - delta_hat) + 2 p_o e
    ddelta/dt  = -p_o^2 e                       (both error poles at -p_o)

Use: ``obs = BalanceOffsetObserver(p_o=1.5)``; each control period
``offset = obs.update(t, lean_xy, M_xy)``; the balance controller then feeds back
``sin(lean - offset)`` and ``cos(lean - offset) * rate`` instead of the raw lean. ``normalised_momentum``
forms M from body rates, wheel speeds and the planar model (RobotParams.balance_model).
Plain logic, time passed in; non-finite inputs are ignored (the estimate holds).
"""
import math

import numpy as np


def lean_angles(up_body):
    """Lean (rad) about body x and body y from the world 'up' direction in base_link (R^T e_z).

    Zero when upright; positive lean about x means gravity's torque about the foot is along +x
    (dM_x/dt = sin(lean_x)), likewise for y.
    """
    ux, uy, uz = float(up_body[0]), float(up_body[1]), float(up_body[2])
    return np.array([math.atan2(uy, uz), math.atan2(-ux, uz)])


def normalised_momentum(body_rates, wheel_speeds, model, allocation):
    """M (s) per axis x, y: (H11_i w_i + I_w (B w_wheels)_i) / (m g c).

    body_rates: base_link rad/s; wheel_speeds: (right, left) rad/s relative to the body;
    model: RobotParams.balance_model(leg_extension, gravity); allocation: RobotParams
    .allocation_matrix() (columns a_R, a_L in body x-y).
    """
    mgc = model["m"] * model["g"] * model["c"]
    h11 = np.asarray(model["I0"]) + model["Iw"]
    wheel = model["Iw"] * (np.asarray(allocation) @ np.asarray(wheel_speeds, dtype=float))
    return (h11 * np.asarray(body_rates, dtype=float)[:2] + wheel) / mgc


class BalanceOffsetObserver:
    """Second-order observer of the balance offset, independently per roll/pitch axis."""

    def __init__(self, p_o=1.5, max_offset=math.radians(10.0), max_dt=0.1, initial_offset=(0.0, 0.0)):
        if not (p_o > 0 and math.isfinite(p_o)):
            raise ValueError(f"balance offset observer: p_o must be > 0, got {p_o!r}")
        self.p_o, self.max_offset, self.max_dt = float(p_o), float(max_offset), float(max_dt)
        self.offset = np.array(initial_offset, dtype=float)
        self.m_hat = None
        self.last_t = None
        self.ignored = 0

    def reset(self, offset=None):
        """Forget the momentum estimate (e.g. after a jump); keep or set the offset."""
        if offset is not None:
            self.offset = np.array(offset, dtype=float)
        self.m_hat, self.last_t = None, None

    def update(self, t, lean_xy, momentum_xy):
        """Advance to time t (s) with leans (rad) and normalised momenta (s); returns the offset.

        (Two axes as Python floats: numpy's per-call cost would dominate at 500 Hz.)"""
        try:
            (lx, ly), (mx, my) = [float(v) for v in lean_xy], [float(v) for v in momentum_xy]
        except (TypeError, ValueError):             # not 2 numbers each: ignored like NaN
            lx = ly = mx = my = math.nan
        if not (math.isfinite(t) and math.isfinite(lx + ly + mx + my)):
            self.ignored += 1
            return self.offset.copy()
        if self.m_hat is None or self.last_t is None or not (0.0 < t - self.last_t <= self.max_dt):
            self.m_hat, self.last_t = np.array((mx, my)), t      # (re)start: M_hat from the measurement
            return self.offset.copy()
        dt = t - self.last_t
        self.last_t = t
        (hx, hy), (ox, oy) = self.m_hat.tolist(), self.offset.tolist()
        ex, ey = mx - hx, my - hy
        p, lim = self.p_o, self.max_offset
        self.m_hat = np.array((hx + dt * (math.sin(lx - ox) + 2.0 * p * ex),
                               hy + dt * (math.sin(ly - oy) + 2.0 * p * ey)))
        k = dt * p * p
        self.offset = np.array((min(max(ox - k * ex, -lim), lim), min(max(oy - k * ey, -lim), lim)))
        return self.offset.copy()
