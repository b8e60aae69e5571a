"""``attitude_estimator`` node: :class:`leap_estimation.pipeline.EstimatorPipeline` on each
/imu/data_raw, answering with /imu/data of the same header.stamp (REP-145: orientation of
base_link in world, angular_velocity and linear_acceleration in base_link), plus
/leap/balance_offset (balancing, leaning), /leap/odom, /leap/liftoff_velocity and /diagnostics.
Parameters: see doc/estimation.md and config/estimation.yaml.
"""
import dataclasses
import math

from leap_msgs_py import msg
from leap_msgs_py.qos import (QoSProfile, qos_profile_latched, qos_profile_reliable_last,
                              qos_profile_control_input, qos_profile_sensor_data)
from leap_msgs_py.robot_model import RobotParams
from leap_msgs_py.runtime import Node, run_node
from leap_estimation.attitude_ukf import UkfParams
from leap_estimation.pipeline import EstimatorPipeline, PipelineConfig

NODE_NAME = "attitude_estimator"


def declare_config(node):
    """Declare every estimator parameter (defaults from the dataclasses) and build the config."""
    def default(f):
        return f.default_factory() if f.default is dataclasses.MISSING else f.default
    ukf = {f.name: node.declare_parameter(f.name, default(f)).value for f in dataclasses.fields(UkfParams)}
    pipe = {f.name: node.declare_parameter(f.name, default(f)).value
            for f in dataclasses.fields(PipelineConfig) if f.name != "ukf"}
    params = UkfParams(**ukf)
    if not (params.gravity >= 0 and math.isfinite(params.gravity)):
        raise ValueError(f"{NODE_NAME}: gravity must be >= 0 m/s^2 (0: measure), got {params.gravity!r}")
    if pipe["odom_decimation"] < 1:
        raise ValueError(f"{NODE_NAME}: odom_decimation must be >= 1, got {pipe['odom_decimation']}")
    return PipelineConfig(ukf=params, **pipe)


def imu_message(header, est):
    m = msg.Imu()
    m.header.stamp = msg.Time(sec=header.stamp.sec, nanosec=header.stamp.nanosec)
    m.header.frame_id = "base_link"
    o, w, a = m.orientation, m.angular_velocity, m.linear_acceleration
    o.x, o.y, o.z, o.w = (float(v) for v in est.quaternion)
    w.x, w.y, w.z = (float(v) for v in est.rates)
    a.x, a.y, a.z = (float(v) for v in est.accel)
    m.orientation_covariance = est.orientation_cov.ravel().tolist()
    m.angular_velocity_covariance = est.rates_cov.ravel().tolist()
    m.linear_acceleration_covariance = est.accel_cov.ravel().tolist()
    return m


def odom_message(stamp, est):
    m = msg.Odometry()
    m.header.stamp = msg.Time(sec=stamp.sec, nanosec=stamp.nanosec)
    m.header.frame_id, m.child_frame_id = "world", "base_link"
    p, q, o = est.odom.position, est.quaternion, est.odom
    m.pose.pose.position = msg.Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
    m.pose.pose.orientation = msg.Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))
    cov = [0.0] * 36
    for i in range(3):
        cov[7 * (i + 3)] = float(est.orientation_cov[i, i])
    m.pose.covariance = cov
    # twist: linear in world (the odometry frame), angular in base_link (body rates)
    m.twist.twist.linear = msg.Vector3(x=float(o.velocity[0]), y=float(o.velocity[1]), z=float(o.velocity[2]))
    m.twist.twist.angular = msg.Vector3(x=float(est.rates[0]), y=float(est.rates[1]), z=float(est.rates[2]))
    return m


class AttitudeEstimatorNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.robot = RobotParams.from_node(self)
        self.pipeline = EstimatorPipeline(self.robot, declare_config(self))
        self.diag_period = self.declare_parameter("diagnostics_period", 1.0).value
        self.check_stale = self.declare_parameter("check_stale", True).value
        self._last_diag = None
        self._used_since_diag = 0
        self.pub_imu = self.create_publisher(msg.Imu, "/imu/data", qos_profile_sensor_data)
        self.pub_offset = self.create_publisher(msg.Vector3Stamped, "/leap/balance_offset", qos_profile_reliable_last)
        self.pub_odom = self.create_publisher(msg.Odometry, "/leap/odom", QoSProfile(depth=10))
        self.pub_liftoff = self.create_publisher(msg.Vector3Stamped, "/leap/liftoff_velocity", QoSProfile(depth=10))
        self.pub_diag = self.create_publisher(msg.DiagnosticArray, "/diagnostics", QoSProfile(depth=10))
        self.create_subscription(msg.Imu, "/imu/data_raw", self.on_imu, qos_profile_control_input)
        self.create_subscription(msg.JointState, "/joint_states", self.on_joints, qos_profile_control_input)
        self.create_subscription(msg.String, "/leap/mode", self.on_mode, qos_profile_latched)
        self.create_subscription(msg.Bool, "~/calibrate_gyro", self.on_calibrate, QoSProfile(depth=1))

    def on_mode(self, m):
        self.pipeline.on_mode(m.data)

    def on_calibrate(self, m):
        if m.data:
            self.get_logger().info("gyro bias calibration requested: keep the robot still")
            self.pipeline.request_calibration()

    def on_joints(self, m):
        t = msg.ns_from_stamp(m.header.stamp) * 1e-9
        if not self.pipeline.on_joint_states(t, list(m.name), list(m.position), list(m.velocity), list(m.effort)):
            self.get_logger().warn("/joint_states without finite wheel_right, wheel_left, leg; ignored",
                                   throttle_duration_sec=5.0)

    def on_imu(self, m):
        t = msg.ns_from_stamp(m.header.stamp) * 1e-9
        now = self.get_clock().now().nanoseconds * 1e-9 if self.check_stale else None
        av, la = m.angular_velocity, m.linear_acceleration
        est = self.pipeline.on_imu(t, (av.x, av.y, av.z), (la.x, la.y, la.z), now=now)
        if est is not None:
            self._used_since_diag += 1
            # offset and liftoff first: a controller computing on this /imu/data then has them
            self._publish_extras(m.header.stamp, est)
            self.pub_imu.publish(imu_message(m.header, est))
        self._maybe_diagnostics(t, m.header.stamp)

    def _publish_extras(self, stamp, est):
        if est.balance_offset is not None:
            out = msg.Vector3Stamped()
            out.header.stamp, out.header.frame_id = msg.Time(sec=stamp.sec, nanosec=stamp.nanosec), "base_link"
            out.vector = msg.Vector3(x=float(est.balance_offset[0]), y=float(est.balance_offset[1]), z=0.0)
            self.pub_offset.publish(out)
        if est.liftoff is not None:
            t_lo, v = est.liftoff
            out = msg.Vector3Stamped()
            out.header.stamp, out.header.frame_id = msg.stamp_from_ns(int(round(t_lo * 1e9))), "world"
            out.vector = msg.Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))
            self.pub_liftoff.publish(out)
            self.get_logger().info(f"liftoff velocity {[round(float(x), 3) for x in v]} m/s")
        if est.odom is not None:
            self.pub_odom.publish(odom_message(stamp, est))

    def _maybe_diagnostics(self, t, stamp):
        if self._last_diag is None:
            self._last_diag = t
        if not (t - self._last_diag >= self.diag_period or t < self._last_diag):
            return
        period = max(t - self._last_diag, 1e-9)
        values = self.pipeline.diagnostics()
        values["rate_hz"] = f"{self._used_since_diag / period:.1f}"
        dropped = sum(int(v) for k, v in values.items() if k.startswith("dropped_"))
        level = 0 if self._used_since_diag > 0 else 2
        text = "ok" if level == 0 else "no IMU samples used"
        if level == 0 and values["calibrating"] == "true":
            level, text = 1, "calibrating gyro bias"
        status = msg.DiagnosticStatus(level=msg.diagnostic_level(level), name=NODE_NAME, message=f"{text}; {dropped} dropped",
                                      hardware_id="leap",
                                      values=[msg.KeyValue(key=k, value=v) for k, v in values.items()])
        arr = msg.DiagnosticArray(status=[status])
        arr.header.stamp = msg.Time(sec=stamp.sec, nanosec=stamp.nanosec)
        self.pub_diag.publish(arr)
        self._last_diag, self._used_since_diag = t, 0


def main(args=None):
    raise SystemExit(run_node(AttitudeEstimatorNode, args))
