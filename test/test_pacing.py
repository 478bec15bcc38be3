"""pacing.max_recorder_lead: a lockstep plant never runs further ahead of the recorder's
written states than the lead, resumes when the recorder catches up, and ends with a clear
error when it never does."""
import time

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from space_docking.errors import ConfigError
from space_docking.nodes.apm_controller import ApmControl1
from space_docking.nodes.common import make_executor
from space_docking.nodes.plant_simulator import PlantSimulator
from space_docking.run import configs
from space_docking.scenario import load_scenario

LEAD = 50


def _nodes(ctx, timeout=60.0, duration=2.0):
    import rclpy
    sc = load_scenario("space_robot_control1")
    args = ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])
    plant = PlantSimulator(context=ctx, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[
                               Parameter("duration", value=duration),
                               Parameter("pacing.max_recorder_lead", value=LEAD),
                               Parameter("pacing.timeout", value=timeout)])
    ctrl = ApmControl1(context=ctx, namespace=sc.namespace, cli_args=args)
    rec = rclpy.create_node("bag_recorder", namespace=sc.namespace, context=ctx)
    pub = rec.create_publisher(Clock, "~/progress",
                               QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    ex = make_executor(ctx)
    for n in (plant, ctrl, rec):
        ex.add_node(n)
    return plant, ctrl, rec, pub, ex


def _spin(ex, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)


def _written(pub, k, dt_ns=10_000_000):
    m = Clock()
    m.clock.sec, m.clock.nanosec = divmod(k * dt_ns, 1_000_000_000)
    pub.publish(m)


def _spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    return cond()


def test_the_plant_waits_for_the_recorder_and_resumes(ros_context):
    """Waits on conditions, not on time: a slow machine only makes it slower. The holds of
    0.3 s check that nothing happens (the plant stays paused), which no load can fake."""
    plant, ctrl, rec, pub, ex = _nodes(ros_context)
    try:
        # no progress yet: the plant stops one state beyond the lead, and stays there
        assert _spin_until(ex, lambda: plant.pacing["pauses"] == 1, 60.0), plant.k
        _spin(ex, 0.3)
        assert plant.k == LEAD + 1 and plant.counts["published"] <= LEAD + 1
        assert plant.pacing["pauses"] == 1 and not plant.done.done()
        _written(pub, 40)  # one more lead's worth, then waiting again
        assert _spin_until(ex, lambda: plant.pacing["pauses"] == 2, 60.0), plant.k
        _spin(ex, 0.3)
        assert plant.k == 40 + LEAD + 1 and plant.pacing["pauses"] == 2
        _written(pub, 200)  # the whole run: it finishes
        ex.spin_until_future_complete(plant.done, timeout_sec=60.0)
        assert plant.done.result() == 0 and plant.k == 200
        rep = plant.report()
        assert rep["pacing"]["pauses"] == 2 and rep["pacing"]["paused_s"] >= 0.6
        assert rep["states_published"] >= 201
    finally:
        for n in (plant, ctrl, rec):
            n.destroy_node()


def test_a_recorder_that_never_catches_up_ends_the_run(ros_context):
    plant, ctrl, rec, pub, ex = _nodes(ros_context, timeout=0.5)
    try:
        ex.spin_until_future_complete(plant.done, timeout_sec=20.0)
        assert plant.done.result() == 1
        assert "the recorder fell behind" in plant.error and "pacing.timeout" in plant.error
        assert plant.k == LEAD + 1
    finally:
        for n in (plant, ctrl, rec):
            n.destroy_node()


def test_a_lead_too_short_for_the_progress_reports_is_refused():
    with pytest.raises(ConfigError, match="pacing.max_recorder_lead.*at least 50"):
        configs(load_scenario("space_robot_control1"),
                {"plant_simulator": {"pacing.max_recorder_lead": 10}})
