"""The numeric core of :class:`~leap_estimation.attitude_ukf.AttitudeUKF`, written for speed.

filterpy's ``UnscentedKalmanFilter`` and ``MerweScaledSigmaPoints`` stay the filter objects
(weights, ``x``, ``P``, ``Q``, ``sigmas_f`` are theirs); only their generic paths are replaced
for this 6-state / 3-measurement filter: all 13 sigma points in a handful of whole-array numpy
calls on preallocated buffers, LAPACK ``dpotrf`` called directly (scipy's and numpy's wrappers
cost 4x more than the factorisation), and Python floats for the 3x3 and 4x4 constants of a step.
The equations are filterpy's (same sigma points, unscented transform, gain, covariance update);
the results agree with plain per-sigma-point filterpy use to rounding (~1e-15).

Every call here is on small arrays, so numpy's per-call cost (~1 us) is what the step costs:
the code is arranged to make few calls, not few flops.
"""
import math

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter
from scipy.linalg.lapack import dpotrf

from leap_estimation import quat

# (u (x) s) for quaternion rows u, s, as ((u_i s_j) flattened over i, j) @ _PRODUCT: Hamilton
# product in (x, y, z, w) order
_PRODUCT = np.zeros((16, 4))
for _i, _j, _k, _sign in [(3, 0, 0, 1), (0, 3, 0, 1), (1, 2, 0, 1), (2, 1, 0, -1),
                          (3, 1, 1, 1), (0, 2, 1, -1), (1, 3, 1, 1), (2, 0, 1, 1),
                          (3, 2, 2, 1), (0, 1, 2, 1), (1, 0, 2, -1), (2, 3, 2, 1),
                          (3, 3, 3, 1), (0, 0, 3, -1), (1, 1, 3, -1), (2, 2, 3, -1)]:
    _PRODUCT[4 * _i + _j, _k] = _sign
# (a/2, 1) (x) s for a chart vector a (3) and a quaternion s: the rows of u = x, y, z scaled by
# 1/2 (so a enters unscaled), the w row (u_w = 1) added separately as "+ s"
_CHART_PRODUCT = _PRODUCT[:12] * 0.5

# up_in_body((e/2, 1)) ~ quadratic forms of u = (e, 2) (any scale: the ratio is scale-free):
# columns 2 (x z - y w), 2 (y z + x w), w^2 + z^2 - x^2 - y^2, |u|^2, over (u_i u_j) flattened
_UP_FORMS = np.zeros((16, 4))
for _i, _j, _k, _v in [(0, 2, 0, 1), (2, 0, 0, 1), (1, 3, 0, -1), (3, 1, 0, -1),
                       (1, 2, 1, 1), (2, 1, 1, 1), (0, 3, 1, 1), (3, 0, 1, 1),
                       (3, 3, 2, 1), (2, 2, 2, 1), (0, 0, 2, -1), (1, 1, 2, -1),
                       (0, 0, 3, 1), (1, 1, 3, 1), (2, 2, 3, 1), (3, 3, 3, 1)]:
    _UP_FORMS[4 * _i + _j, _k] = _v


def cholesky_upper(P):
    """U with U^T U = P (scipy.linalg.cholesky's result), by LAPACK dpotrf without the wrappers."""
    U, info = dpotrf(P, lower=0, clean=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"covariance not positive definite (dpotrf info {info})")
    return U


class FastMerwe(MerweScaledSigmaPoints):
    """Merwe scaled sigma points: x + [0; U; -U] * sqrt(n + lambda) in one matrix product."""

    def __init__(self, n, alpha, beta, kappa):
        super().__init__(n, alpha, beta, kappa)
        self._spread = np.vstack([np.zeros(n), np.eye(n), -np.eye(n)]) * math.sqrt(alpha ** 2 * (n + kappa))

    def sigma_points(self, x, P):
        return x + self._spread @ cholesky_upper(P)


def step_matrix_T(p, r):
    """The 16 entries (row-major) of M^T for the map s -> p (x) s (x) r of single quaternions
    (tuples, x, y, z, w order): row c of M^T is p (x) e_c (x) r for the basis quaternion e_c."""
    px, py, pz, pw = p
    return [*quat.mul1((pw, pz, -py, -px), r), *quat.mul1((-pz, pw, px, -py), r),
            *quat.mul1((py, -px, pw, -pz), r), *quat.mul1(p, r)]


def rotation_matrix(q):
    """The 9 entries (row-major) of the rotation matrix of one unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
            2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
            2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]


def inverse3(m):
    """Inverse (nested lists) of a 3x3 matrix (nested lists) by cofactors."""
    (a, b, c), (d, e, f), (g, h, i) = m
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * A + b * B + c * C
    if det == 0.0 or not math.isfinite(det):
        raise np.linalg.LinAlgError("singular innovation covariance")
    k = 1.0 / det
    return [[A * k, (c * h - b * i) * k, (b * f - c * e) * k],
            [B * k, (a * i - c * g) * k, (c * d - a * f) * k],
            [C * k, (b * g - a * h) * k, (a * e - b * d) * k]]


class FastUKF(UnscentedKalmanFilter):
    """filterpy's UKF with predict/update specialised to the attitude filter's models.

    ``predict(dt, q_ref=, q_ref_next=, omega=)`` (tuples of floats): each sigma point
    ``[e, b]`` becomes ``[chart^-1(chart(e) (x) q_ref (x) exp((omega - b) dt) (x) q_ref_next^-1), b]``.
    ``update(z, R=var, q_ref=)``: ``z`` (3 floats) specific force / g in base_link, ``R`` a scalar
    (isotropic variance), ``h([e, b]) = R(chart(e) (x) q_ref)^T e_z``.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        n = 2 * self._dim_x + 1
        self._phi = np.empty((n, 4))
        self._phi[:, 3] = 1e-150          # th^2 + 1e-300: no 0/0 at zero rate, exact otherwise
        self._expq = np.empty((n, 4))
        self._u = np.empty((n, 4))
        self._u[:, 3] = 2.0
        self._ones4 = np.ones(4)
        self._step_T = np.empty((4, 4))         # per-step constants, filled in place
        self._rot = np.empty((3, 3))

    def predict(self, dt=None, UT=None, fx=None, q_ref=None, q_ref_next=None, omega=None):
        sig = self.points_fn.sigma_points(self.x, self.P)
        conj_next = (-q_ref_next[0], -q_ref_next[1], -q_ref_next[2], q_ref_next[3])
        shared_T = self._step_T
        shared_T.reshape(16)[:] = step_matrix_T(q_ref, conj_next)
        phi, expq = self._phi, self._expq
        np.subtract((omega[0] * dt, omega[1] * dt, omega[2] * dt), sig[:, 3:] * dt, out=phi[:, :3])
        th = np.sqrt((phi * phi) @ self._ones4)
        half = th * 0.5
        np.cos(half, out=expq[:, 3])
        np.multiply(phi[:, :3], (np.sin(half) / th)[:, None], out=expq[:, :3])
        step = expq @ shared_T
        n = len(sig)
        err = (sig[:, :3, None] * step[:, None, :]).reshape(n, 12) @ _CHART_PRODUCT + step
        np.multiply(err[:, :3], (2.0 / err[:, 3])[:, None], out=sig[:, :3])
        x = self.Wm @ sig
        y = sig - x
        P = (y.T * self.Wc) @ y + self.Q
        self.sigmas_f = self.points_fn.sigma_points(x, P)
        self.x = self.x_prior = x
        self.P = self.P_prior = P

    def update(self, z, R=None, UT=None, hx=None, q_ref=None):
        sig = self.sigmas_f
        u = self._u
        u[:, :3] = sig[:, :3]
        n = len(sig)
        forms = (u[:, :, None] * u[:, None, :]).reshape(n, 16) @ _UP_FORMS
        rot = self._rot
        rot.reshape(9)[:] = rotation_matrix(q_ref)
        h = (forms[:, :3] / forms[:, 3:]) @ rot
        zp = self.Wm @ h
        dz = h - zp
        dzw = dz.T * self.Wc
        S = (dzw @ dz).tolist()
        for i in range(3):
            S[i][i] += R
        SI = np.array(inverse3(S))
        pxz_T = dzw @ (sig - self.x)
        K = pxz_T.T @ SI
        self.x = self.x_post = self.x + K @ (np.array(z) - zp)
        self.P = self.P_post = self.P - K @ pxz_T          # = P - K S K^T
        self.K, self.S, self.SI = K, S, SI
