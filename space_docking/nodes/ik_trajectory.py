"""``ik_trajectory``: plans the reference trajectory and publishes it as a look-up table.

Parameters: ``trajectory.*`` and ``planning.*`` (:mod:`space_docking.planning.config`) and
the shared ``model.*`` (link lengths and joint limits; ``/**:`` in the params file).

Publishes, both reliable and transient-local (late joiners get the latest):

- ``joint_trajectory`` (trajectory_msgs/JointTrajectory): the whole sampled trajectory,
  every point with ``positions``, ``velocities``, ``accelerations`` [rad, rad/s, rad/s^2]
  and ``time_from_start``; ``header.stamp`` is the time origin in sim time, 0 (the run's
  start), so a point's time is its ``time_from_start``. Controllers interpolate it
  (quintic) at the state's time;
- ``desired_path`` (nav_msgs/Path): the tip path of the table, for plots, in the plane
  of motion as the plant's ``end_effector/pose`` gives it (``position.x, position.y`` =
  the plane's ``(y, z)`` [m], yaw = ``q1 + q2``), each pose stamped with its time; for
  the six-joint arm (``trajectory.type: attitude_sweep``) the wind-tunnel model's pose
  in world axes.

The path goes out before the trajectory (a controller starts on the trajectory).
``ros2 param set`` on any of its parameters re-plans; an infeasible request is refused
(the one-line planning error is the SetParametersResult's reason and is logged) and the
previous trajectory stays. At start-up an infeasible trajectory ends the node with exit
code 2 and one line.
"""
from __future__ import annotations

import math
import sys

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from space_docking.errors import ConfigError
from space_docking.models import NAME_SPEC
from space_docking.nodes.common import spin_node
from space_docking.nodes.diagnostics import trajectory_diagnostics
from space_docking.nodes.params import check_file_values, declare, reject_unknown
from space_docking.params import check
from space_docking.tracking_run import (desired_path, plan_trajectory, planning_model,
                                        resolve_trajectory_params, times_to_ns,
                                        trajectory_specs)

TRAJECTORY_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
NS_PER_S = 1_000_000_000


def trajectory_message(table) -> JointTrajectory:
    """The table as a JointTrajectory (times as integer ns, values as float64)."""
    msg = JointTrajectory()
    msg.header.stamp = Time(sec=0, nanosec=0)
    msg.joint_names = list(table.joint_names)
    ns = times_to_ns(table.times)
    pos, vel, acc = table.positions, table.velocities, table.accelerations
    points = []
    for k in range(len(table)):
        pt = JointTrajectoryPoint()
        pt.positions = pos[k].tolist()
        pt.velocities = vel[k].tolist()
        pt.accelerations = acc[k].tolist()
        t = int(ns[k])
        pt.time_from_start = Duration(sec=t // NS_PER_S, nanosec=t % NS_PER_S)
        points.append(pt)
    msg.points = points
    return msg


def path_message(table, lengths, frame: str) -> Path:
    """The tip path of the table (FK of its positions) as a nav_msgs/Path."""
    xy = desired_path(table, lengths)
    yaw = table.positions[:, 0] + table.positions[:, 1]
    ns = times_to_ns(table.times)
    msg = Path()
    msg.header.frame_id = frame
    poses = []
    for k in range(len(table)):
        ps = PoseStamped()
        t = int(ns[k])
        ps.header.stamp = Time(sec=t // NS_PER_S, nanosec=t % NS_PER_S)
        ps.header.frame_id = frame
        ps.pose.position.x, ps.pose.position.y = float(xy[k, 0]), float(xy[k, 1])
        ps.pose.orientation.z = math.sin(0.5 * float(yaw[k]))
        ps.pose.orientation.w = math.cos(0.5 * float(yaw[k]))
        poses.append(ps)
    msg.poses = poses
    return msg


def pose_path_message(table, model, frame: str) -> Path:
    """The task frame's poses along the table (``model.pose`` of its positions: centre
    [m] and attitude, world axes) as a nav_msgs/Path, for a 3-D arm."""
    ns = times_to_ns(table.times)
    msg = Path()
    msg.header.frame_id = frame
    poses = []
    for k in range(len(table)):
        x = model.pose(table.positions[k])
        ps = PoseStamped()
        t = int(ns[k])
        ps.header.stamp = Time(sec=t // NS_PER_S, nanosec=t % NS_PER_S)
        ps.header.frame_id = frame
        p, o = ps.pose.position, ps.pose.orientation
        p.x, p.y, p.z = (float(c) for c in x[:3])
        o.x, o.y, o.z, o.w = (float(c) for c in x[3:7])
        poses.append(ps)
    msg.poses = poses
    return msg


class IkTrajectory(Node):
    """Plans from its parameters, publishes the table and the desired path; re-plans on set."""

    def __init__(self, **kwargs):
        super().__init__("ik_trajectory", **kwargs)
        model_name = declare(self, (NAME_SPEC,))["model.name"]
        self.specs = {s.name: s for s in trajectory_specs(model_name)}
        self.values = declare(self, self.specs.values())
        check_file_values(self, self.specs.values(), kwargs.get("cli_args"))
        reject_unknown(self, self.specs)
        self.plan, self.table = plan_trajectory(self.values)  # PlanningError: exit 2
        self._pending = None
        self.revision = 0  # trajectories published so far
        self._frame = self.get_namespace().strip("/") or "world"
        self.pub_traj = self.create_publisher(JointTrajectory, "joint_trajectory",
                                              TRAJECTORY_QOS)
        self.pub_path = self.create_publisher(Path, "desired_path", TRAJECTORY_QOS)
        self.diagnostics = trajectory_diagnostics(self)  # /diagnostics, 1 Hz wall
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._after_set)
        self._publish()

    # ------------------------------------------------------------------ re-planning
    def _on_set(self, params) -> SetParametersResult:
        """Validate and plan the requested values; refuse (keeping the old plan) if they
        are infeasible."""
        values = dict(self.values)
        try:
            for p in params:
                if p.name not in self.specs:
                    continue  # use_sim_time and the like
                if p.name == "model.name" and p.value != values["model.name"]:
                    raise ConfigError("parameter 'model.name' cannot change while running")
                value = p.value
                if self.specs[p.name].type.endswith("_array") and value is not None:
                    value = list(value)
                values[p.name] = check(self.specs[p.name], value)
            values = resolve_trajectory_params(values)
            planned = plan_trajectory(values)
        except ConfigError as err:  # PlanningError included
            reason = str(err)
            self.get_logger().error(f"re-plan refused, previous trajectory kept: {reason}")
            self._pending = None
            return SetParametersResult(successful=False, reason=reason)
        self._pending = (values, planned)
        return SetParametersResult(successful=True)

    def _after_set(self, params) -> None:
        if self._pending is None:
            return
        self.values, (self.plan, self.table) = self._pending
        self._pending = None
        self._publish()

    # ------------------------------------------------------------------ output
    def _publish(self) -> None:
        """The desired path first, then the trajectory: a controller starts on the
        trajectory, and the plant with its first command, so everything heavy is done and
        sent by then (the six-joint arm's path, 4,001 poses and 330 KB, took this process
        and its readers a few hundred ms while a 1 kHz run was starting)."""
        model = planning_model(self.values)
        if hasattr(model, "l1"):
            lengths = (float(model.l1), float(model.l2))
            path = path_message(self.table, lengths, self._frame)
        else:  # the six-joint arm: the model's pose along the table
            path = pose_path_message(self.table, model, self._frame)
        trajectory = trajectory_message(self.table)
        self.pub_path.publish(path)
        self.pub_traj.publish(trajectory)
        self.revision += 1
        self.get_logger().info(f"trajectory {self.revision} ({self.values['trajectory.type']}): "
                               f"{self.plan.summary()}")


def main(args=None) -> None:
    sys.exit(spin_node(IkTrajectory, args))


if __name__ == "__main__":
    main()
