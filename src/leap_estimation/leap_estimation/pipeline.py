"""Everything the ``attitude_estimator`` node computes, as one plain class (no middleware), so the
node and ``leap-replay`` run exactly the same code on the same inputs.

Inputs: IMU samples in imu_link (``on_imu``), joint states (``on_joint_states``), the mode
(``on_mode``). Each accepted IMU sample yields an :class:`ImuEstimate` (attitude, rates and
specific force in base_link, covariances, and when due the balance offset, odometry, liftoff).
"""
import math
from dataclasses import dataclass, field

import numpy as np

from leap_estimation import quat
from leap_estimation.accel_calibration import AccelCorrection
from leap_estimation.attitude_ukf import AttitudeUKF, UkfParams
from leap_estimation.balance_offset import BalanceOffsetObserver, lean_angles, normalised_momentum
from leap_estimation.odometry import OdometryEstimator

JOINTS = ("wheel_right", "wheel_left", "leg")
OFFSET_MODES = ("balancing", "leaning")
PIVOT_MODES = ("balancing", "leaning")
STILL_MODES = ("idle", "fallen", "estop")   # no controller moves the robot: calibration allowed


@dataclass
class PipelineConfig:
    ukf: UkfParams = field(default_factory=UkfParams)
    observer_pole: float = 1.5           # p_o (1/s) of the balance-offset observer
    odom_decimation: int = 5             # /leap/odom every N IMU samples
    joint_state_timeout: float = 0.05    # s: older joint states are not used (stale)
    # accelerometer calibration (leap-accel-calibrate), imu_link: f = accel_scale * (f_raw - accel_bias)
    accel_bias: list = field(default_factory=lambda: [0.0, 0.0, 0.0])     # m/s^2
    accel_scale: list = field(default_factory=lambda: [1.0, 1.0, 1.0])


@dataclass
class ImuEstimate:
    t: float
    quaternion: np.ndarray        # (x, y, z, w) world <- base_link
    rates: np.ndarray             # base_link, rad/s, bias removed
    accel: np.ndarray             # specific force, base_link, m/s^2
    orientation_cov: np.ndarray   # 3x3, rad^2, about world axes
    rates_cov: np.ndarray         # 3x3
    accel_cov: np.ndarray         # 3x3
    balance_offset: object = None     # np.ndarray (x, y) rad, or None
    odom: object = None               # odometry.OdomState or None
    liftoff: object = None            # (t, v world) on the liftoff sample


def mount_rotation(rpy):
    """base_link <- imu_link rotation matrix of robot.imu.rotation_rpy (fixed-axis r, p, y)."""
    return quat.to_matrix(quat.from_rpy(*[float(v) for v in rpy]))


class EstimatorPipeline:
    def __init__(self, robot, config=None):
        self.robot = robot
        self.cfg = cfg = config or PipelineConfig()
        self.ukf = AttitudeUKF(cfg.ukf)
        self.g = self.ukf.p.gravity
        self.observer = BalanceOffsetObserver(cfg.observer_pole)
        self.odom = OdometryEstimator(robot, gravity=self.g)
        self.r_mount = mount_rotation(robot.get("imu.rotation_rpy"))
        self._mount_rows = [tuple(row) for row in self.r_mount.tolist()]
        self._mount_identity = bool(np.array_equal(self.r_mount, np.eye(3)))
        self.imu_offset = np.asarray(robot.get("imu.offset"), dtype=float)
        self.accel_correction = AccelCorrection(cfg.accel_bias, cfg.accel_scale)
        self.allocation = robot.allocation_matrix()
        self.mode = "idle"            # until /leap/mode says otherwise
        self.joints = None            # (t, {name: (pos, vel, effort)})
        self.joint_errors = 0
        self.samples = 0
        self._models = {}

    # ---- inputs ------------------------------------------------------------------------------
    def on_mode(self, mode):
        self.mode = str(mode).strip()

    def on_joint_states(self, t, names, positions, velocities, efforts=()):
        """Store the named joints; returns False (and counts) if one is missing or not finite."""
        try:
            index = {n: i for i, n in enumerate(names)}
            vals = {}
            for n in JOINTS:
                i = index[n]
                pos, vel = float(positions[i]), float(velocities[i])
                eff = float(efforts[i]) if len(efforts) > i else 0.0
                if not (math.isfinite(pos) and math.isfinite(vel) and math.isfinite(eff)):
                    raise ValueError(n)
                vals[n] = (pos, vel, eff)
        except (KeyError, IndexError, ValueError, TypeError):
            self.joint_errors += 1
            return False
        self.joints = (float(t), vals)
        return True

    def request_calibration(self):
        self.ukf.request_calibration()

    # ---- one IMU sample ----------------------------------------------------------------------
    def _joint_values(self, t):
        if self.joints is None or abs(t - self.joints[0]) > self.cfg.joint_state_timeout:
            return None
        return self.joints[1]

    def on_imu(self, t, gyro_imu, accel_imu, now=None):
        """Filter one raw sample (imu_link); returns an ImuEstimate, or None if it was dropped."""
        gyro = self._to_base(gyro_imu)
        accel = self._to_base(self.accel_correction.apply(accel_imu) if len(accel_imu) == 3 else accel_imu)
        joints = self._joint_values(t)
        if self.g != self.ukf.p.gravity:            # gravity being measured (parameter 0)
            self.g = self.ukf.p.gravity
            self.odom.set_gravity(self.g)
        ext = joints["leg"][0] if joints else 0.0
        pivot = self.imu_offset - self.robot.foot_point(ext) if self.mode in PIVOT_MODES else None
        still = self.mode in STILL_MODES
        learning = self.ukf.gravity_learning
        if not self.ukf.update(t, gyro, accel, now=now, pivot_to_imu=pivot, may_be_still=still):
            return None
        if learning and not self.ukf.gravity_learning:
            self._heading_after_gravity_learnt()
        self.samples += 1
        q, rates, P = self.ukf.quaternion, self.ukf.rates.copy(), self.ukf.covariance
        est = ImuEstimate(t, q, rates, np.array(accel, dtype=float), P[:3, :3], *self._sensor_covariances(P))
        if joints is not None:
            self._joint_outputs(est, joints, ext)
        return est

    def _heading_after_gravity_learnt(self):
        """At low gravity the filter starts from one accelerometer sample that is tens of degrees
        off (noise ~half of g on Enceladus); when the measured gravity restarts the tilt, the
        heading carried over from that start is as wrong (measured: 25 deg of yaw, so a jump
        leaves 25 deg sideways). The robot was still while gravity was measured, so the heading is
        restarted too (zero twist about world z, as the start-up calibration does). Where one
        sample's tilt is good (above ~1.3 m/s^2), nothing changes."""
        p = self.ukf.p
        one_sample = 2.0 * p.accel_noise_density * math.sqrt(0.5 / 0.002) / p.gravity
        if one_sample > p.initial_tilt_std:
            up = quat.up_in_body(np.array(self.ukf.q_ref, dtype=float))
            self.ukf.q_ref = tuple(quat.tilt_from_up(up).tolist())

    def _to_base(self, v):
        """imu_link -> base_link of 3 values, as floats (numpy's per-call cost dominates on
        3-vectors); other lengths are passed on for the filter's input checks to refuse."""
        if len(v) != 3:
            return v
        a, b, c = float(v[0]), float(v[1]), float(v[2])
        if self._mount_identity:
            return [a, b, c]
        return [r0 * a + r1 * b + r2 * c for r0, r1, r2 in self._mount_rows]

    def _sensor_covariances(self, P):
        p = self.ukf.p
        dt = 0.002
        gyro_var = p.gyro_noise_density ** 2 * 0.5 / dt + P.diagonal()[3:]
        accel_var = p.accel_noise_density ** 2 * 0.5 / dt
        return np.diag(gyro_var), np.eye(3) * accel_var

    def _joint_outputs(self, est, joints, ext):
        wheels = (joints["wheel_right"][1], joints["wheel_left"][1])
        if self.mode in OFFSET_MODES:
            model = self._model(ext)
            m = normalised_momentum(est.rates, wheels, model, self.allocation)
            est.balance_offset = self.observer.update(est.t, lean_angles(quat.up_in_body(est.quaternion)), m)
        else:
            self.observer.reset()
        est.liftoff = self.odom.update(est.t, self.mode, est.quaternion, est.rates, est.accel, wheels,
                                       ext, joints["leg"][1])
        if self.samples % self.cfg.odom_decimation == 0 or est.liftoff is not None:
            est.odom = self.odom.state

    def _model(self, ext):
        key = (round(ext, 3), self.g)     # the planar model changes slowly with the leg extension
        if key not in self._models:
            if len(self._models) > 512:
                self._models.clear()
            self._models[key] = self.robot.balance_model(key[0], self.g)
        return self._models[key]

    # ---- diagnostics -------------------------------------------------------------------------
    def diagnostics(self):
        """Key/value strings for /diagnostics."""
        u = self.ukf
        values = {f"dropped_{k}": str(v) for k, v in u.dropped.items()}
        values.update({
            "samples_used": str(self.samples),
            "accel_used": str(u.accel_used),
            "accel_gated": str(u.accel_gated),
            "gyro_bias_dps": " ".join(f"{math.degrees(b):.4f}" for b in u.bias),
            "calibrating": str(u.calibration.active).lower(),
            "calibrations_done": str(u.calibration.done),
            "calibrations_failed": str(u.calibration.failed),
            "joint_state_errors": str(self.joint_errors),
            "balance_offset_deg": " ".join(f"{math.degrees(o):.4f}" for o in self.observer.offset),
            "mode": self.mode,
            "gravity": f"{self.g:.4f}" + (" (measuring)" if self.ukf.gravity_learning else ""),
        })
        return values
