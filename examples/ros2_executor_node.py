"""A ROS 2 node that flies a mitlnav plan: odometry in, ``cmd_vel`` out, at a parameter rate.

Run (in a sourced ROS 2 environment, with mitlnav installed in the same Python)::

    python3 examples/ros2_executor_node.py --ros-args -p world:=specs/lab_robot.yaml -p control_rate:=20.0

Parameters: ``world`` (a mitlnav world file; its ``formula:`` or ``spec:`` is the mission),
``control_rate`` (Hz; default the world's ``robot.control_rate``, else 20), ``odom_topic`` (``odom``),
``cmd_topic`` (``cmd_vel``). The node subscribes to ``nav_msgs/Odometry``, keeps the latest pose
with its stamp, and on every timer tick hands them to :class:`mitlnav.Executor` (the stamp's time
relative to the first one is mission time); it publishes the command as ``geometry_msgs/Twist``:
(v, ω) for a unicycle world (``linear.x``, ``angular.z``), the velocity vector for a single
integrator (``linear.x``, ``linear.y``). It publishes zero and stops its timer when the plan is done,
violated, or the executor refuses a tick (an old or repeated stamp: it waits for a newer pose).

The world's ``robot.latency`` should be what the loop really has, from the pose's stamp to the
command reaching the wheels: the executor predicts the pose forward by it (docs/robot.md). The
poses must be in the world's frame (``frame:`` in the world file, ``map`` by default in docs/logs.md).

This file is an example, not part of the package or of its tests: it needs ``rclpy``, ``nav_msgs``
and ``geometry_msgs``, which come with ROS 2, not with pip.
"""

from __future__ import annotations

import math

import rclpy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node

from mitlnav import Executor, api
from mitlnav.control.executor import ExecutorError


def yaw(q) -> float:  # noqa: ANN001 - a geometry_msgs/Quaternion
    """The heading θ of a quaternion (rotation about z)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class MitlnavExecutor(Node):
    """Odometry → mitlnav.Executor → cmd_vel (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__("mitlnav_executor")
        world_file = self.declare_parameter("world", "").get_parameter_value().string_value
        if not world_file:
            raise SystemExit("set the world file: --ros-args -p world:=path/to/world.yaml")
        self.world = api.load_world(world_file)
        self.plan = api.plan(api.spec_of_world(self.world), self.world)
        for w in self.plan.warnings:
            self.get_logger().warning(w)
        rate = self.declare_parameter("control_rate", self.world.robot.control_rate or 20.0).value
        odom = self.declare_parameter("odom_topic", "odom").value
        cmd = self.declare_parameter("cmd_topic", "cmd_vel").value
        self.executor_ = Executor(self.plan, self.world)
        self.unicycle = self.world.robot.is_unicycle
        self.pose: tuple[float, tuple[float, ...]] | None = None
        self.last_stamp: float | None = None
        self.pub = self.create_publisher(Twist, cmd, 10)
        self.create_subscription(Odometry, odom, self.on_odom, 10)
        self.timer = self.create_timer(1.0 / float(rate), self.on_tick)
        self.get_logger().info(f"flying {world_file} at {rate:g} Hz: {odom} → {cmd}")

    def on_odom(self, msg: Odometry) -> None:
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        p = msg.pose.pose
        state = (
            (p.position.x, p.position.y, yaw(p.orientation))
            if self.unicycle
            else (p.position.x, p.position.y)
        )
        self.pose = (stamp, state)

    def on_tick(self) -> None:
        if self.pose is None or self.pose[0] == self.last_stamp:
            return  # no pose yet, or no newer one since the last tick: the last command is held
        stamp, state = self.pose
        try:
            command = self.executor_.step(stamp, state)
        except ExecutorError as e:
            self.get_logger().warning(f"tick refused: {e}")
            return
        self.last_stamp = stamp
        twist = Twist()
        if self.unicycle:
            twist.linear.x, twist.angular.z = command.u
        else:
            twist.linear.x, twist.linear.y = command.u[0], command.u[1]
        self.pub.publish(twist)
        for tau, t in command.events.items():
            self.get_logger().info(f"{tau} = {t:.3f} s ({command.mode})")
        if command.status != "running":
            self.pub.publish(Twist())
            self.timer.cancel()
            self.get_logger().info(f"plan {command.status}: {command.reason}")


def main() -> None:
    rclpy.init()
    node = MitlnavExecutor()
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
