"""The stack's loopback-only transport, seen from another "host": a network namespace.

A run in the test's own namespace; an intruder in a namespace the test makes, joined
by a veth pair (10.213.7.x/30, the tests' own), UDP only (namespaces share /dev/shm,
a remote host has no shared memory), announcing by unicast to the host's veth address
only. Needs root and ``ip netns``: skipped otherwise.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import netns
from space_docking import transport

pytestmark = pytest.mark.skipif(netns.unavailable() is not None,
                                reason=str(netns.unavailable()))

INTRUDER = r"""
import json, sys, time
import rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
rclpy.init(args=None)  # a process of its own, written as a user writes a tool
node = rclpy.create_node("intruder")
pub = node.create_publisher(JointState, "/space_robot/effort_command", 10)
states = []
node.create_subscription(JointState, "/space_robot/joint_states", lambda m: states.append(1),
                         qos_profile_sensor_data)
deadline = time.monotonic() + float(sys.argv[1])
while time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.1)
    names = set(node.get_node_names())
    if pub.get_subscription_count() and states and {"plant_simulator", "apm_control1"} <= names:
        break
print(json.dumps({"nodes": sorted(node.get_node_names()),
                  "subscribers": pub.get_subscription_count(), "states": len(states)}))
"""


@pytest.fixture
def net():
    """A :class:`netns.Net`, torn down on every exit path (processes killed first)."""
    n = netns.Net()
    try:
        yield n
    finally:
        n.close()
        assert not n.leftovers(), "network namespaces left behind"


def intruder_env(domain: int, own: str, peer: str, tmp: Path) -> dict[str, str]:
    """An intruder that knows where the host is: UDP only, unicast to ``peer``.

    Its transport is the stack's own multi-host profile (own address, peer named,
    no shared memory, no multicast): the most a participant elsewhere could do."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("FASTRTPS_", "FASTDDS_", "SPACE_DOCKING_DDS", "ROS_"))}
    path = transport.write_profile(transport.Link(own, (peer,), shm=False), tmp)
    env.update({transport.PROFILE_ENV: str(path), "ROS_AUTOMATIC_DISCOVERY_RANGE":
                "SYSTEM_DEFAULT", "ROS_DOMAIN_ID": str(domain), "ROS_STATIC_PEERS": peer})
    return env


def host_env(domain: int, profile: bool) -> dict[str, str]:
    """The user's shell: LOCALHOST, a domain; ``profile`` False opts out of the stack's."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("FASTRTPS_", "FASTDDS_", "SPACE_DOCKING_DDS", "ROS_"))}
    env.update({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(domain)})
    if not profile:
        env[transport.OURS_ENV] = "off"
    return env


def _wait_for_nodes(ctx, names, timeout):
    import rclpy
    node = rclpy.create_node("watcher", context=ctx)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if set(names) <= set(node.get_node_names()):
                return True
            time.sleep(0.2)
        return False
    finally:
        node.destroy_node()


def _probe_run(net, tmp_path, domain, profile: bool, ctx_factory):
    """Start a real-time launch in the host namespace, then the intruder; return what it saw."""
    ns = net.namespace("in")
    (_, host_addr), (_, intr_addr) = net.veth(None, ns)
    out = tmp_path / ("with" if profile else "without")
    launcher = net.popen(None, [sys.executable, "-m", "space_docking.cli", "launch",
                                "space_robot_control1", "--realtime", "--no-record",
                                "--out", str(out), "--domain-id", str(domain),
                                "--set", "plant_simulator.duration=40.0",
                                "--set", "plant_simulator.thread_priority=0",
                                "--set", "apm_control1.thread_priority=0"],
                         env=host_env(domain, profile), stdout=subprocess.DEVNULL,
                         stderr=subprocess.STDOUT)
    try:
        ctx = ctx_factory(domain, profile)
        assert _wait_for_nodes(ctx, ["plant_simulator", "apm_control1"], 30), \
            "the run did not come up in 30 s"
        script = tmp_path / "intruder.py"
        script.write_text(INTRUDER)
        r = subprocess.run(netns.Net.wrap(ns, [sys.executable, str(script), "8"]),
                           env=intruder_env(domain, intr_addr, host_addr, tmp_path),
                           capture_output=True, text=True, timeout=40)
        assert r.returncode == 0, r.stderr[-2000:]
        seen = json.loads(r.stdout.strip().splitlines()[-1])
        assert launcher.poll() is None, "the run ended while the intruder looked"
        return seen
    finally:
        if launcher.poll() is None:
            os.killpg(launcher.pid, signal.SIGINT)
            try:
                launcher.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(launcher.pid, signal.SIGKILL)


@pytest.fixture
def local_context():
    """An rclpy context in the test process with the host's settings (profile or not)."""
    import rclpy
    from rclpy.context import Context
    made = []

    def make(domain, profile):
        # The in-process participant follows the test session's own settings (the stack's
        # profile); it only watches that the run is up, which both settings allow.
        ctx = Context()
        rclpy.init(context=ctx, domain_id=domain)
        made.append(ctx)
        return ctx

    try:
        yield make
    finally:
        for ctx in made:
            ctx.try_shutdown()


@pytest.mark.slow
def test_intruder_in_another_namespace_is_shut_out(net, tmp_path, ros_domain, local_context):
    """With the stack's profile, a participant behind a veth that names this host as its
    static peer discovers none of the run's nodes and matches no subscriber.

    Catches: rmw's LOCALHOST transports (or a profile with no interface allow-list) left
    in place, which bind every interface; the control case below proves the intruder
    would otherwise get in."""
    seen = _probe_run(net, tmp_path, ros_domain, True, local_context)
    assert seen["subscribers"] == 0, seen
    assert seen["states"] == 0, seen
    assert not {"plant_simulator", "apm_control1"} & set(seen["nodes"]), seen


@pytest.mark.slow
def test_intruder_gets_in_without_the_profile(net, tmp_path, ros_domain, local_context):
    """The same run opted out of the profile (``SPACE_DOCKING_DDS_PROFILE=off``, plain
    LOCALHOST): the intruder discovers the nodes and its command publisher matches the
    plant. This is the hole the profile closes; without this case the test above could
    pass because the intruder's own setup was broken."""
    seen = _probe_run(net, tmp_path, ros_domain + 1, False, local_context)
    assert seen["subscribers"] >= 1, seen
    assert seen["states"] > 0, seen
    assert {"plant_simulator", "apm_control1"} <= set(seen["nodes"]), seen
