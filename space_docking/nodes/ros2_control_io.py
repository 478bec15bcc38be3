"""ros2_control's topics, for a controller in front of a ros2_control robot and for the plant
standing in for one (``command_interface: ros2_control``).

As effort_controllers/JointGroupEffortController and joint_state_broadcaster use them:

- commands: std_msgs/Float64MultiArray on ``<effort_controller>/commands`` (relative to the
  namespace), one value per joint in the configured ``joints`` order, no names, no stamp;
- states: sensor_msgs/JointState on ``/joint_states`` with names, in any order.

Controller side (:func:`controller_io`): each ``/joint_states`` message is put into the
model's joint order by name (a message missing a joint is not answered, warned) and goes to
the law as usual, at the message's stamp; the effort goes out as Float64MultiArray in the
``ros2_control.joints`` order (default: the model's actuated joints). Real time only: these
messages carry no step stamp, so a lockstep plant could not match answers to states.

Plant side (:class:`PlantCommandIO`): the plant publishes its state on ``/joint_states`` as
well, and takes Float64MultiArray commands with ros2_control's rules: a message of the
wrong length or with a non-finite value is dropped and counted (``rejected``
``length_mismatch`` / ``non_finite``), the last good command is held for as long as no new
one comes (JointGroupEffortController has no timeout; the plant's stale-command zeroing is
off in this mode). ``joints`` may order the joints differently from the model.
"""
from __future__ import annotations

import math

from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from space_docking.errors import ConfigError
from space_docking.nodes.common import take_waiting, unspun_subscription
from space_docking.nodes.wire import JointStateData

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
NS = 1_000_000_000


def _joints(values, actuated) -> list[str]:
    joints = list(values.get("ros2_control.joints", ()) or actuated)
    if sorted(joints) != sorted(actuated):
        raise ConfigError(f"parameter 'ros2_control.joints' = {joints}: expected the actuated "
                          f"joints {list(actuated)} in some order")
    return joints


def commands_topic(values) -> str:
    return values.get("ros2_control.effort_controller", "effort_controller").rstrip("/") + \
        "/commands"


# ---------------------------------------------------------------------------- controller
class ControllerIO:
    """The controller's ros2_control side: state in by name, Float64MultiArray out."""

    def __init__(self, ctrl):
        v = ctrl.cfg.values
        self.ctrl = ctrl
        self.joints = _joints(v, ctrl.actuated)
        self._order = [ctrl.actuated.index(j) for j in self.joints]
        self._index = {n: i for i, n in enumerate(ctrl.joint_names)}
        self.pub = ctrl.create_publisher(Float64MultiArray, commands_topic(v), QOS)
        self.sub = ctrl.create_subscription(JointState, v.get("ros2_control.joint_states",
                                                              "/joint_states"),
                                            self._on_joint_states, QOS)

    def _on_joint_states(self, msg: JointState) -> None:
        names = list(msg.name)
        n = len(self.ctrl.joint_names)
        pos, vel = [math.nan] * n, [math.nan] * n
        for i, name in enumerate(names):
            j = self._index.get(name)
            if j is not None and i < len(msg.position) and i < len(msg.velocity):
                pos[j], vel[j] = msg.position[i], msg.velocity[i]
        if any(map(math.isnan, pos)):
            missing = [nm for nm, p in zip(self.ctrl.joint_names, pos) if math.isnan(p)]
            self.ctrl._warn("bad_state", f"/joint_states without {missing}: not answered")
            return
        st = msg.header.stamp
        self.ctrl._on_state(JointStateData(st.sec, st.nanosec, "", list(self.ctrl.joint_names),
                                           tuple(pos), tuple(vel), ()))

    def encode(self, effort) -> Float64MultiArray:
        return Float64MultiArray(data=[float(effort[i]) for i in self._order])


# ---------------------------------------------------------------------------- the plant
class PlantCommandIO:
    """The plant's ros2_control side: /joint_states out, Float64MultiArray commands in."""

    def __init__(self, plant):
        v = plant.cfg.values
        if not plant.realtime:
            raise ConfigError("parameter 'command_interface' = 'ros2_control': expected mode "
                              "realtime (ros2_control commands carry no step stamp)")
        self.plant = plant
        self.joints = _joints(v, plant.actuated)
        self._order = [self.joints.index(j) for j in plant.actuated]  # model i <- msg slot
        plant._hold_last_command = True  # JointGroupEffortController has no timeout
        self.pub = plant.create_publisher(JointState, v.get("ros2_control.joint_states",
                                                            "/joint_states"), QOS)
        # taken by the plant's tick (plant_realtime.take_commands), as the native commands
        self.sub = unspun_subscription(plant._command_node, Float64MultiArray,
                                       plant.resolve_topic_name(commands_topic(v)), QOS)

    def take(self) -> None:
        """The commands that came since the last tick, in the order they came."""
        for msg, _info in take_waiting(self.sub, raw=False):
            self._on_commands(msg)

    def _on_commands(self, msg: Float64MultiArray) -> None:
        p = self.plant
        data = list(msg.data)
        if len(data) != len(self.joints) or not all(map(math.isfinite, data)):
            p.counts["received"] += 1  # (a good one is counted by the plant's _on_command)
        if len(data) != len(self.joints):
            p._reject("length_mismatch", f"{len(data)} values, expected {len(self.joints)} "
                      f"({', '.join(self.joints)})", p.rejected)
            return
        if not all(map(math.isfinite, data)):
            p._reject("non_finite", f"values {data}", p.rejected)
            return
        effort = [data[i] for i in self._order]
        p._on_command(*divmod(p.t_ns, NS), list(p.actuated), effort)

    def publish_state(self, sec: int, nanosec: int, q, v, effort) -> None:
        msg = JointState(name=list(self.plant.joint_names), position=list(q),
                         velocity=list(v), effort=list(effort))
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        self.pub.publish(msg)


__all__ = ["ControllerIO", "PlantCommandIO", "commands_topic"]
