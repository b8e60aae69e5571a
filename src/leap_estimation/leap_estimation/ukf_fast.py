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
# row products u_i s_j flattened over (i, j) as two column selections ("take" is the cheapest
# numpy way to build them for 13 rows): i over 3 (chart) or 4 (quaternion) columns, j over 4
_OUTER_I3, _OUTER_J3 = np.repeat(np.arange(3), 4), np.tile(np.arange(4), 3)
_OUTER_I4, _OUTER_J4 = np.repeat(np.arange(4), 4), np.tile(np.arange(4), 4)
# the same for u ordered (w, x, y, z)
_W_FIRST = [3, 0, 1, 2]
_UP_FORMS_W_FIRST = _UP_FORMS[[4 * _W_FIRST[i] + _W_FIRST[j] for i in range(4) for j in range(4)]]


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

    def deviations(self, P):
        """sigma_points(x, P) - x."""
        return self._spread @ cholesky_upper(P)


def left_entries(p):
    """The 16 entries (row-major, a tuple) of L(p), p (x) s = L(p) s, for one quaternion (x, y, z, w)."""
    px, py, pz, pw = p
    return (pw, -pz, py, px, pz, pw, -px, py, -py, px, pw, pz, -px, -py, -pz, pw)


def right_entries(r):
    """The 16 entries (row-major) of Rm(r), s (x) r = Rm(r) s, for one quaternion (x, y, z, w)."""
    rx, ry, rz, rw = r
    return (rw, rz, -ry, rx, -rz, rw, rx, ry, ry, -rx, rw, rz, -rx, -ry, -rz, rw)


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

    The chart 2 v / w of a product does not depend on the scale of its factors, so ``exp(phi)``
    enters as ``exp(phi) / cos(|phi| / 2) = (h tan|h| / |h|, 1)`` with ``h = phi / 2``, and ``chart(e)`` as
    ``(e, 2)``. The update works on one buffer per sigma point, ``[h (3), 2, e (3), b (3)]``: one
    weighted mean and one product give the innovation covariance and the cross covariance
    together (residuals from the sigma points' weighted mean, which is ``x`` to rounding).
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        n = self._num_sigmas
        self._phi = np.empty((n, 4))
        self._phi[:, 3] = 1e-150          # |phi/2|^2 + 1e-300: no 0/0 at zero rate, exact otherwise
        self._expq = np.empty((n, 4))
        self._expq[:, 3] = 1.0
        self._ones4 = np.ones(4)
        self._quat_matrices = np.empty((2, 4, 4))      # L(q_ref), Rm(q_next^-1): filled in place
        self._quat_flat = self._quat_matrices.reshape(32)
        self._left_T, self._right_T = self._quat_matrices[0].T, self._quat_matrices[1].T
        self._rot = np.empty((3, 3))
        self._rot_flat = self._rot.reshape(9)
        self._rows = np.empty((n, 4 + self._dim_x))
        self._rows[:, 3] = 2.0
        self._sigmas_view = self._rows[:, 4:]
        self._wc_column = self.Wc[:, None].copy()

    def predict(self, dt=None, UT=None, fx=None, q_ref=None, q_ref_next=None, omega=None):
        sig = self.points_fn.sigma_points(self.x, self.P)
        qn = q_ref_next
        self._quat_flat[:] = left_entries(q_ref) + right_entries((-qn[0], -qn[1], -qn[2], qn[3]))
        phi, expq, h = self._phi, self._expq, 0.5 * dt          # phi: half the rotation vector
        np.subtract((omega[0] * h, omega[1] * h, omega[2] * h), sig[:, 3:] * h, out=phi[:, :3])
        th = np.sqrt((phi * phi) @ self._ones4)
        np.multiply(phi[:, :3], (np.tan(th) / th)[:, None], out=expq[:, :3])
        step = (expq @ self._right_T) @ self._left_T            # q_ref (x) exp (x) q_next^-1
        err = (sig.take(_OUTER_I3, axis=1) * step.take(_OUTER_J3, axis=1)) @ _CHART_PRODUCT + step
        np.multiply(err[:, :3], (2.0 / err[:, 3])[:, None], out=sig[:, :3])
        x = self.Wm @ sig
        y = sig - x
        P = (y * self._wc_column).T @ y + self.Q
        np.add(x, self.points_fn.deviations(P), out=self._sigmas_view)
        self.sigmas_f = self._sigmas_view
        self.x = self.x_prior = x
        self.P = self.P_prior = P

    def update(self, z, R=None, UT=None, hx=None, q_ref=None):
        rows = self._rows
        if self.sigmas_f is not self._sigmas_view:       # set elsewhere (e.g. across a gap)
            self._sigmas_view[:] = self.sigmas_f
        u = rows[:, 3:7]                                   # (2, e): chart(e) up to scale
        forms = (u.take(_OUTER_I4, axis=1) * u.take(_OUTER_J4, axis=1)) @ _UP_FORMS_W_FIRST
        self._rot_flat[:] = rotation_matrix(q_ref)
        np.matmul(forms[:, :3] / forms[:, 3:], self._rot, out=rows[:, :3])
        mean = self.Wm @ rows
        dev = rows - mean
        cov = (dev[:, :3] * self._wc_column).T @ dev       # [S - R, ., P_xz^T]
        S = cov[:, :3].tolist()
        for i in range(3):
            S[i][i] += R
        SI = np.array(inverse3(S))
        pxz_T = cov[:, 4:]
        K = pxz_T.T @ SI
        self.x = self.x_post = self.x + K @ np.subtract(z, mean[:3])
        self.P = self.P_post = self.P - K @ pxz_T          # = P - K S K^T
        self.K, self.S, self.SI = K, S, SI
