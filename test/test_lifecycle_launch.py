"""`space-docking launch` drives the controllers' lifecycle itself (issue 17): they start
with autostart false, lifecycle_manager configures then activates them through their
change_state services, the plant waits for the expected controller to be active, and a
failed transition is one line naming the node and the transition, every process stopped.
"""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.parameter import Parameter


def spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    return cond()


def _files(sc):
    return ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])


def test_launch_plan_hands_the_transitions_to_launch():
    """The scenario's controller gets autostart false and the plant start.wait_for_active;
    a switch's later controller stays with the plant (not managed). Catches a launch that
    leaves autostart on (the node would not wait for launch) or manages the switch target
    (it would be active before its switch: two controllers answering)."""
    from space_docking.run import configs, launch_plan
    from space_docking.scenario import load_scenario
    sc = load_scenario("space_robot_control2_hold")
    pc, cc = configs(sc)
    plan = launch_plan(sc, pc, cc)
    assert plan.managed == ["apm_control2"]
    assert plan.overrides["apm_control2"]["autostart"] is False
    assert plan.overrides["joint_hold"]["autostart"] is False  # the plant's, at the switch
    assert plan.overrides["plant_simulator"]["start.wait_for_active"] is True
    assert plan.overrides["plant_simulator"]["expected_controller"] == "/space_robot/apm_control2"


def test_manager_configures_activates_and_names_a_refusal(ros_context):
    """drive() through the services: a bad parameter makes configure refused (exit 2, the
    line names node and transition, the node stays unconfigured and alive); fixed, the node
    goes to active. Catches a manager that activates without checking configure's answer."""
    from space_docking.nodes.apm_controller import ApmControl1
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.lifecycle_manager import EXIT_REFUSED, drive, failure_of
    from space_docking.scenario import load_scenario
    sc = load_scenario("space_robot_control1")
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=_files(sc),
                       parameter_overrides=[Parameter("autostart", value=False),
                                            Parameter("state_timeout", value=-1.0)])
    mgr = rclpy.create_node("manager", context=ros_context)
    ex = make_executor(ros_context)
    ex.add_node(ctrl)
    ex.add_node(mgr)
    said = []
    code, line = drive(mgr, ex, ["/space_robot/apm_control1"], 10.0, say=said.append)
    assert code == EXIT_REFUSED
    assert line == "lifecycle: /space_robot/apm_control1: configure refused"
    assert failure_of(line) == ("/space_robot/apm_control1", "configure")
    assert ctrl.lifecycle_state() == "unconfigured" and said == []
    ctrl.set_parameters([Parameter("state_timeout", value=0.0)])
    code, line = drive(mgr, ex, ["/space_robot/apm_control1"], 10.0, say=said.append)
    assert (code, line) == (0, "")
    assert ctrl.lifecycle_state() == "active" and ctrl.active
    assert said[0].startswith("lifecycle: /space_robot/apm_control1: active (")


def test_plant_waits_for_a_late_activation(ros_context):
    """Plant and controller in process, the controller configured (its topics exist, so
    the old wait would start) but activated 0.5 s later: the plant publishes no state until
    then and the run completes with every step answered once. Catches a plant that starts
    on an inactive controller (re-published states, duplicates in the bag)."""
    from space_docking.nodes.apm_controller import ApmControl1
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.lifecycle_support import LifecycleClient
    from space_docking.nodes.plant_simulator import PlantSimulator
    from space_docking.scenario import load_scenario
    sc = load_scenario("space_robot_control1")
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=_files(sc),
                       parameter_overrides=[Parameter("autostart", value=False)])
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=_files(sc),
                           parameter_overrides=[
                               Parameter("duration", value=0.2),
                               Parameter("expected_controller",
                                         value="/space_robot/apm_control1"),
                               Parameter("start.wait_for_active", value=True)])
    mgr = rclpy.create_node("manager", context=ros_context)
    ex = make_executor(ros_context)
    for n in (ctrl, plant, mgr):
        ex.add_node(n)
    cl = LifecycleClient(mgr, "/space_robot/apm_control1")
    assert cl.transition("configure", ex) is True
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    assert not plant._started and plant.counts["published"] == 0
    assert any("to be active" in m and "inactive" in m for m in plant._waiting_for())
    assert cl.transition("activate", ex) is True
    assert spin_until(ex, lambda: plant.done.done(), 20.0)
    assert plant.done.result() == 0
    assert plant.k == 20 and plant.counts["accepted"] == 20
    assert plant.counts["published"] == 21  # states 0..20, none re-published
    for n in (ctrl, plant, mgr):
        n.destroy_node()


def _alive_with(path: Path) -> list[int]:
    out = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if str(path).encode() in cmd and int(pid) != os.getpid():
            out.append(int(pid))
    return out


def test_launch_names_a_transition_that_fails_and_stops_everything(tmp_path, ros_env):
    """A transition with no answer in time (--lifecycle-timeout 0.001 s, before discovery
    can find the service): one line naming the node and 'configure', exit 1, no traceback,
    and no process of the run left. Catches a launch that hangs on the manager or leaves
    the recorder and plant running."""
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "space_docking.cli", "launch", "space_robot_control2",
         "--out", str(out), "--set", "plant_simulator.duration=0.2",
         "--lifecycle-timeout", "0.001"],
        env=ros_env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("space-docking: error")]
    assert len(errors) == 1, proc.stderr
    assert "/space_robot/apm_control2: lifecycle transition 'configure' failed" in errors[0]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert _alive_with(out) == []
    with pytest.raises(Exception, match="lifecycle-timeout 0: expected a wall time > 0"):
        from space_docking.run import launch_scenario
        launch_scenario("space_robot_control2", tmp_path / "x", lifecycle_timeout=0.0)


class _Future:
    def __init__(self, result=None):
        self._result = result

    def done(self):
        return self._result is not None

    def result(self):
        return self._result


class _Service:
    """A change_state or get_state service that answers as scripted: each call takes the
    next answer (None: never answered)."""

    def __init__(self, answers):
        self.answers, self.calls = list(answers), 0
        self.srv_name = "fake"

    def service_is_ready(self):
        return True

    def call_async(self, request):
        self.calls += 1
        return _Future(self.answers.pop(0) if self.answers else None)

    def remove_pending_request(self, fut):
        pass


class _Executor:
    def spin_once(self, timeout_sec=0.0):
        pass


def _changed(success):
    from lifecycle_msgs.srv import ChangeState
    return ChangeState.Response(success=success)


def _state(label):
    from lifecycle_msgs.srv import GetState
    res = GetState.Response()
    res.current_state.label = label
    return res


@pytest.mark.parametrize("change, states, expected, calls", [
    # answered at once: as it says
    ([True], [], True, 1),
    ([False], [], False, 1),
    # unanswered: the node busy with a long configure answers get_state only when done;
    # not asked again (asked again, it refused: a 'configure refused' in CI)
    ([None, False], [None, "configuring", "inactive"], True, 1),
    # unanswered and lost: asked again, and done
    ([None, True], ["unconfigured"], True, 2),
    # asked again and refused, but the node is then in the goal state: the first did it
    ([None, False], ["unconfigured", "inactive"], True, 2),
    # asked again and refused, the node not configured: refused
    ([None, False], ["unconfigured", "unconfigured"], False, 2),
])
def test_a_retried_transition_counts_what_the_first_request_did(monkeypatch, change, states,
                                                                 expected, calls):
    """lifecycle_manager.transition with scripted services (no DDS; RETRY shortened): a
    refusal of a retried request is a success when the node is then in the goal state."""
    from space_docking.nodes import lifecycle_manager as lm
    monkeypatch.setattr(lm, "RETRY", 0.01)

    class Client:
        pass
    client = Client()
    client.change = _Service([None if c is None else _changed(c) for c in change])
    client.get = _Service([None if s is None else _state(s) for s in states])
    assert lm.transition(client, "configure", _Executor(), timeout=5.0) is expected
    assert client.change.calls == calls
