"""``self_righting_controller``: from lying on a side to standing on the foot (paper Fig. 10-11).

Commands ``/joint_commands`` only in mode ``self_righting`` (one per ``/imu/data``, same stamp,
``frame_id`` = mode); the phase machine is :class:`leap_control.self_righting.SelfRighting`,
restarted each time the mode is entered. Publishes ``righted`` (then the mode supervisor switches
to ``balancing``) or, after ``max_attempts`` failed attempts, ``righting_failed`` (-> ``fallen``)
on ``/leap/events`` (std_msgs/String, reliable, depth 50).
"""
from dataclasses import fields

import numpy as np

from leap_control.control_common import ModeGatedController
from leap_control.modes import Mode
from leap_control.rolling import rotation_from_quaternion
from leap_control.rolling_node import RawGyro, imu_rotation
from leap_control.self_righting import SelfRighting, SelfRightingConfig
from leap_msgs_py import msg
from leap_msgs_py.qos import QoSProfile, qos_profile_control_input
from leap_msgs_py.runtime import run_node

EVENTS_QOS = QoSProfile(depth=50)


class SelfRightingControllerNode(ModeGatedController):
    ACTIVE_MODES = frozenset({Mode.SELF_RIGHTING})

    def __init__(self, **kwargs):
        super().__init__("self_righting_controller", **kwargs)
        values = {}
        for f in fields(SelfRightingConfig):
            default = getattr(SelfRightingConfig, f.name)
            values[f.name] = type(default)(self.declare_parameter(f.name, default).value)
        gravity = float(self.declare_parameter("gravity", 9.81).value)
        self.logic = SelfRighting(self.robot, SelfRightingConfig(**values), gravity=gravity)
        self.events = self.create_publisher(msg.String, "/leap/events", EVENTS_QOS)
        self.phase = None
        self.imu_rot = imu_rotation(self.robot)
        self.raw_gyro = RawGyro(self.imu_rot)
        self.raw_accel, self.raw_accel_ns = None, None
        self.create_subscription(msg.Imu, "/imu/data_raw", self._on_raw_imu, qos_profile_control_input)

    def _on_raw_imu(self, m):
        """Raw gyro (bias averaged while lying still and not rolling) and specific force, in
        base_link: the phase machine's own attitude through the flip (see SelfRighting.update)."""
        stamp = msg.ns_from_stamp(m.header.stamp)
        j = self.joints
        wheels_still = j is not None and max(abs(j.velocity["wheel_right"]), abs(j.velocity["wheel_left"])) < 0.2
        resting = self.active_mode is None or self.logic.phase in ("settle", "failed")
        av, la = m.angular_velocity, m.linear_acceleration
        self.raw_gyro.update(stamp, (av.x, av.y, av.z), wheels_still and resting)
        f = self.imu_rot @ np.array([la.x, la.y, la.z], dtype=float)
        if np.all(np.isfinite(f)):
            self.raw_accel, self.raw_accel_ns = f, stamp

    def on_activate(self, mode, sample, joints):
        self.logic.reset(sample.t)
        self.phase = None

    def compute(self, mode, sample, joints):
        rot = rotation_from_quaternion(sample.quaternion)
        gyro = self.raw_gyro.corrected(sample.t, sample.gyro)
        fresh = self.raw_accel_ns is not None and abs(self.raw_accel_ns * 1e-9 - sample.t) <= 0.005
        efforts, event = self.logic.update(
            sample.t, rot, sample.quaternion, gyro,
            (joints.velocity["wheel_right"], joints.velocity["wheel_left"]),
            joints.position["leg"], joints.velocity["leg"], accel=self.raw_accel if fresh else None)
        if self.logic.phase != self.phase:
            self.phase = self.logic.phase
            self.get_logger().info(f"self-righting: {self.phase} ({self.logic.attempt} failed attempts so far)")
        if self.logic.phase == "stand" and self.logic.waiting_for:
            self.get_logger().info(f"standing, not yet righted: {', '.join(self.logic.waiting_for)}",
                                   throttle_duration_sec=1.0)
        if event:
            self.events.publish(msg.String(data=event))
            self.get_logger().info(f"event {event}")
        return efforts


def main(args=None):
    raise SystemExit(run_node(SelfRightingControllerNode, args))
