"""The elbow tracking controllers as nodes: ``pd_controller``, ``pd_feedforward_controller``,
``feedback_linearization_controller``, ``sliding_mode_controller``.

Each subscribes ``joint_trajectory`` (trajectory_msgs/JointTrajectory, reliable,
transient-local, as ``ik_trajectory`` publishes it), turns it into a
:class:`~space_docking.planning.JointTable` and interpolates it (quintic on positions,
velocities and accelerations, :func:`space_docking.planning.interpolate`) at the time of
each ``joint_states`` message. Until a trajectory has arrived it does not command. A new
trajectory replaces the old one from the next state on; a malformed one is logged and
ignored (the previous one stays).

Parameters: the law's gains (:mod:`space_docking.control.tracking`), ``model_mismatch``
(``nominal``, the default: the controller's model has the payload frozen at its constant
part; ``matched``: the model.* values as given) and the shared ``model.*``.
``~/internals`` carries the law's internal terms per joint, named ``TERM.JOINT``
(``error.elbow_pitch``, ``s.wrist_pitch``, ...).
"""
from __future__ import annotations

import sys

import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory

from space_docking.errors import ProtocolError
from space_docking.nodes.common import spin_node
from space_docking.nodes.controller import ControllerNode
from space_docking.planning import JointTable, interpolate
from space_docking.planning.messages import table_from_message  # noqa: F401 - importable here too

TRAJECTORY_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)


def flat_internals(info, joint_names) -> dict[str, float]:
    """The law's ``info`` as scalars: per-joint arrays become ``TERM.JOINT`` entries."""
    out: dict[str, float] = {}
    for key, val in info.items():
        arr = np.asarray(val, dtype=float).reshape(-1)
        if arr.size == 1:
            out[key] = float(arr[0])
        elif arr.size == len(joint_names):
            out.update({f"{key}.{name}": float(x) for name, x in zip(joint_names, arr)})
        else:
            out.update({f"{key}.{i}": float(x) for i, x in enumerate(arr)})
    return out


class TrackingController(ControllerNode):
    """A ControllerNode that follows ``joint_trajectory``."""

    needs_reference = True

    def __init__(self, **kwargs):
        self.table: JointTable | None = None
        self.trajectories = 0  # trajectories received and accepted
        super().__init__(**kwargs)

    def configure_extra(self) -> None:
        """At configure: the law with flat internals, the joint_trajectory subscription."""
        law = self.law
        names = self.actuated

        def law_with_flat_internals(t, q, v, ref):
            tau, info = law(t, q, v, ref)
            return tau, flat_internals(info, names)

        self.law = law_with_flat_internals
        self._entities.append(self.create_subscription(
            JointTrajectory, "joint_trajectory", self._on_trajectory, TRAJECTORY_QOS))
        self.get_logger().info(f"{self.cfg.name}: controller model "
                               f"{self.cfg.values['model_mismatch']}; waiting for "
                               "joint_trajectory")

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        try:
            table = table_from_message(msg, self.actuated)
        except ProtocolError as err:
            self.get_logger().error(f"{err}; the previous trajectory is kept")
            return
        self.table = table
        self.trajectories += 1
        self.get_logger().info(f"trajectory {self.trajectories}: {len(table)} points over "
                               f"[{table.start_time:g}, {table.end_time:g}] s")

    def reference(self, t: float):
        return None if self.table is None else interpolate(self.table, t)


class PdController(TrackingController):
    law_name = "pd_controller"


class PdFeedforwardController(TrackingController):
    law_name = "pd_feedforward_controller"


class FeedbackLinearizationController(TrackingController):
    law_name = "feedback_linearization_controller"


class SlidingModeController(TrackingController):
    law_name = "sliding_mode_controller"


CONTROLLERS = {cls.law_name: cls for cls in (PdController, PdFeedforwardController,
                                             FeedbackLinearizationController,
                                             SlidingModeController)}


def main_pd(args=None) -> None:
    sys.exit(spin_node(PdController, args))


def main_pd_feedforward(args=None) -> None:
    sys.exit(spin_node(PdFeedforwardController, args))


def main_feedback_linearization(args=None) -> None:
    sys.exit(spin_node(FeedbackLinearizationController, args))


def main_sliding_mode(args=None) -> None:
    sys.exit(spin_node(SlidingModeController, args))


if __name__ == "__main__":
    main_pd()
