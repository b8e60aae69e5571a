"""``rolling_controller``: differential drive on the side, from ``/cmd_vel`` or a ``/leap/path``.

Commands ``/joint_commands`` only in mode ``rolling`` (one per ``/imu/data``, same stamp,
``frame_id`` = mode). ``/cmd_vel`` older than ``command_timeout`` -> ramp to zero and brake.
A ``/leap/path`` (odometry frame) is followed by pure pursuit; a non-zero ``/cmd_vel`` or an
empty path, or leaving ``rolling``, cancels it. Entering ``rolling`` the wheels are only braked
until the robot lies still on a side (``settle_time``), then no command means hold at rest. Pose (parameter ``odom_source``): ``own`` (default) is the node's dead
reckoning (ground wheel speeds + yaw rate from /imu/data; frame = the robot's pose when rolling
first began, x along its rolling direction); ``leap_odom`` uses ``/leap/odom`` while it is fresh.
"""
import math

import numpy as np

from leap_control.control_common import ModeGatedController
from leap_control.modes import Mode
from leap_control.path_follower import DeadReckoning, PurePursuit, figure_eight
from leap_control.rolling import (RollingConfig, RollingController, ground_wheel_speeds,
                                  lying_side, rolling_heading, rotation_from_quaternion, yaw_rate)
from leap_msgs_py import msg
from leap_msgs_py.qos import qos_profile_control_input, qos_profile_system_default
from leap_msgs_py.runtime import run_node

NODE_SETTLE_TIME = 0.15   # s lying still before the loops drive (see RollingConfig.settle_time)
PATH_PARAMS = {"path_speed": 0.4, "path_lookahead": 0.12, "odom_timeout": 0.1,
               "path_preset_diameter": 1.0}


class RollingControllerNode(ModeGatedController):
    ACTIVE_MODES = frozenset({Mode.ROLLING})

    def __init__(self, **kwargs):
        super().__init__("rolling_controller", **kwargs)
        defaults = RollingConfig(settle_time=NODE_SETTLE_TIME)
        cfg = RollingConfig(**{k: float(self.declare_parameter(k, float(v)).value)
                               for k, v in vars(defaults).items()})
        self.controller = RollingController(self.robot, cfg)
        self.opts = {k: float(self.declare_parameter(k, v).value) for k, v in PATH_PARAMS.items()}
        # "" or "figure_eight": a built-in path started when rolling begins (scenarios, demos)
        self.path_preset = self.declare_parameter("path_preset", "").value
        if self.path_preset not in ("", "figure_eight"):
            raise ValueError(f"rolling_controller: unknown path_preset {self.path_preset!r} "
                             f"(expected '' or 'figure_eight')")
        # "own": the node's dead reckoning; "leap_odom": /leap/odom while fresh, else our own
        self.odom_source = self.declare_parameter("odom_source", "own").value
        if self.odom_source not in ("own", "leap_odom"):
            raise ValueError(f"rolling_controller: unknown odom_source {self.odom_source!r} "
                             f"(expected 'own' or 'leap_odom')")
        self.follower = None
        self.odometry = DeadReckoning()
        self.odom_pose, self.odom_time = None, None
        self.create_subscription(msg.Twist, "/cmd_vel", self._on_cmd_vel, qos_profile_system_default)
        self.create_subscription(msg.Path, "/leap/path", self._on_path, qos_profile_system_default)
        self.create_subscription(msg.Odometry, "/leap/odom", self._on_odom, qos_profile_system_default)
        # raw gyro for the odometry heading: /imu/data rates carry the filter's bias estimate,
        # which wanders in long turns on the side; ours is averaged while the robot is still and
        # not asked to move (not rolling, or no path and no fresh /cmd_vel)
        self.raw_gyro = RawGyro(imu_rotation(self.robot))
        self.create_subscription(msg.Imu, "/imu/data_raw", self._on_raw_imu, qos_profile_control_input)

    def _now(self):
        return self.get_clock().now().nanoseconds * 1e-9

    # --- inputs -------------------------------------------------------------------------------
    def _on_cmd_vel(self, m):
        try:
            self.controller.set_command(float(m.linear.x), float(m.angular.z), self._now())
        except ValueError as exc:
            self.get_logger().error(f"/cmd_vel: {exc}", throttle_duration_sec=1.0)
            return
        if self.follower is not None and (m.linear.x != 0.0 or m.angular.z != 0.0):
            self.get_logger().info("/cmd_vel received: path following cancelled")
            self.follower = None

    def _on_path(self, m):
        points = [(p.pose.position.x, p.pose.position.y) for p in m.poses]
        if not points:
            self.follower = None
            self.get_logger().info("empty /leap/path: path following cancelled")
            return
        try:
            self.follower = self._make_follower(points)
        except ValueError as exc:
            self.get_logger().error(f"/leap/path rejected: {exc}")
            return
        self.get_logger().info(f"following a path of {len(points)} poses, "
                               f"{self.follower.length:.2f} m")

    def _make_follower(self, points):
        return PurePursuit(points, speed=self.opts["path_speed"],
                           lookahead=self.opts["path_lookahead"],
                           max_yaw_rate=self.controller.cfg.max_yaw_rate)

    def _on_raw_imu(self, m):
        av = m.angular_velocity
        stamp = msg.ns_from_stamp(m.header.stamp)
        j = self.joints
        wheels_still = j is not None and max(abs(j.velocity["wheel_right"]), abs(j.velocity["wheel_left"])) < 0.2
        idle = self.active_mode is None or (self.follower is None
                                            and not self.controller.command_is_fresh(stamp * 1e-9))
        self.raw_gyro.update(stamp, (av.x, av.y, av.z), wheels_still and idle)

    def _on_odom(self, m):
        p, q = m.pose.pose.position, m.pose.pose.orientation
        try:
            rot = rotation_from_quaternion((q.x, q.y, q.z, q.w))
        except ValueError as exc:
            self.get_logger().error(f"/leap/odom: {exc}", throttle_duration_sec=1.0)
            return
        if math.isfinite(p.x) and math.isfinite(p.y):
            self.odom_pose = (p.x, p.y, rolling_heading(rot))
            self.odom_time = self._now()

    # --- control ------------------------------------------------------------------------------
    def on_activate(self, mode, sample, joints):
        self.controller.reset()
        if self.path_preset == "figure_eight" and self.follower is None:
            self.follower = self._make_follower(figure_eight(self.opts["path_preset_diameter"]))

    def on_deactivate(self, mode):
        # the pose (stood up, jumped, fell) changes outside rolling while the odometry does not
        # run: an old path would be followed from a wrong pose on the next entry, and its last
        # speed command (or the last /cmd_vel) would still count as fresh for command_timeout
        self.controller.clear_command()
        if self.follower is not None:
            self.get_logger().info("left rolling: path following cancelled")
            self.follower = None

    def _pose(self, t, rot, gyro, joints):
        side = lying_side(rot) or 1
        wheels = (joints.velocity["wheel_right"], joints.velocity["wheel_left"])
        v, _ = self.controller.geometry[side].body_velocity(
            *ground_wheel_speeds(self.robot, rot, gyro, wheels))
        if not self.controller.settled:   # still tumbling: the wheel speeds are no ground motion
            v = 0.0
        own = self.odometry.update(t, v, yaw_rate(rot, self.raw_gyro.corrected(t, gyro)))
        fresh = self.odom_time is not None and self._now() - self.odom_time <= self.opts["odom_timeout"]
        if self.odom_source == "leap_odom" and fresh:
            return self.odom_pose
        return own

    def compute(self, mode, sample, joints):
        rot = rotation_from_quaternion(sample.quaternion)
        pose = self._pose(sample.t, rot, sample.gyro, joints)
        if self.follower is not None:
            v, wz, done = self.follower.update(*pose)
            self.controller.set_command(v, wz, sample.t)
            if done:
                self.get_logger().info("path complete")
                self.follower = None
        speeds = (joints.velocity["wheel_right"], joints.velocity["wheel_left"])
        return self.controller.update(sample.t, rot, sample.gyro, speeds,
                                      joints.position["leg"], joints.velocity["leg"])


def imu_rotation(params):
    """base_link <- imu_link rotation from robot.imu.rotation_rpy (roll, pitch, yaw; rad)."""
    r, p, y = (float(v) for v in params.get("imu.rotation_rpy"))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


class RawGyro:
    """Latest /imu/data_raw gyro in base_link, minus a bias averaged while the robot is still
    (wheels stopped and |gyro - bias| below ``still_rate``; time constant ``tau``)."""

    def __init__(self, rotation, still_rate=0.05, tau=0.2):
        self.rotation, self.still_rate, self.tau = rotation, still_rate, tau
        self.bias = np.zeros(3)
        self.latest, self.latest_ns, self.last_ns = None, None, None

    def update(self, stamp_ns, gyro, still):
        g = self.rotation @ np.asarray(gyro, dtype=float)
        if not np.all(np.isfinite(g)):
            return
        if still and self.last_ns is not None and np.linalg.norm(g - self.bias) < self.still_rate:
            dt = max(0.0, min((stamp_ns - self.last_ns) * 1e-9, 0.05))
            self.bias += (g - self.bias) * min(1.0, dt / self.tau)
        self.last_ns = stamp_ns
        self.latest, self.latest_ns = g, stamp_ns

    def corrected(self, t, fallback):
        """Bias-corrected raw gyro of the sample at ``t`` (s), else ``fallback`` (e.g. /imu/data)."""
        if self.latest is None or abs(self.latest_ns * 1e-9 - t) > 0.005:
            return np.asarray(fallback, dtype=float)
        return self.latest - self.bias


def main(args=None):
    raise SystemExit(run_node(RollingControllerNode, args))
