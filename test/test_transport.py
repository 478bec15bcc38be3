"""The stack's DDS transport profile: what it contains, when it is applied, who can still talk.

No network namespaces here (``test_transport_netns.py`` has the intruder).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import pytest

from space_docking import transport
from space_docking.errors import ConfigError

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"


def _plain_env(**extra) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("FASTRTPS_", "FASTDDS_", "SPACE_DOCKING_DDS", "ROS_"))}
    env.update(extra)
    return env


def test_profile_allows_one_interface_and_no_multicast():
    """The profile's own text: built-in transports off, one UDPv4 allow-list, unicast peers.

    Catches: a profile that keeps the built-in transports (every interface again), that
    forgets the explicit metatraffic locator (Fast DDS then adds a multicast one), or that
    names a multicast group as a peer."""
    root = ET.fromstring(transport.profile_xml(transport.Link("10.0.0.5", ("10.0.0.6",),
                                                              shm=False)))
    part = root.find(f".//{NS}participant")
    assert part.get("is_default_profile") == "true"
    assert part.find(f".//{NS}useBuiltinTransports").text == "false"
    descs = root.findall(f".//{NS}transport_descriptor")
    assert [d.find(f"{NS}type").text for d in descs] == ["UDPv4"]
    assert [a.text for a in descs[0].findall(f".//{NS}interfaceWhiteList/{NS}address")] == \
        ["10.0.0.5"]
    peers = [a.text for a in part.findall(f".//{NS}initialPeersList//{NS}address")]
    assert peers == ["10.0.0.5", "10.0.0.6"]
    meta = [a.text for a in part.findall(f".//{NS}metatrafficUnicastLocatorList//{NS}address")]
    assert meta == ["10.0.0.5"]
    assert part.find(f".//{NS}metatrafficMulticastLocatorList") is None
    loop = ET.fromstring(transport.profile_xml())
    assert [d.find(f"{NS}type").text for d in loop.findall(f".//{NS}transport_descriptor")] \
        == ["UDPv4", "SHM"]
    assert [a.text for a in loop.findall(f".//{NS}initialPeersList//{NS}address")] == \
        ["127.0.0.1"]


@pytest.mark.parametrize("env, why", [
    ({"SPACE_DOCKING_DDS_PROFILE": "off"}, "off"),
    ({"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}, "rmw_cyclonedds_cpp"),
    ({"FASTRTPS_DEFAULT_PROFILES_FILE": "/home/me/mine.xml"}, "your own profile"),
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, "SUBNET"),
    ({"ROS_STATIC_PEERS": "192.168.1.3"}, "ROS_STATIC_PEERS"),
])
def test_a_users_own_settings_are_left_alone(env, why, tmp_path):
    """Each of the user's own choices keeps the stack's profile out, and says why.

    Catches: overwriting a user's profile file or RMW choice."""
    before = dict(env)
    assert why in transport.decide(env, cwd=tmp_path)
    assert transport.apply(env, cwd=tmp_path) is None
    assert env == before


def test_a_default_profile_file_in_the_working_directory_is_the_users(tmp_path):
    (tmp_path / "DEFAULT_FASTRTPS_PROFILES.xml").write_text("<dds/>")
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert transport.apply(env, cwd=tmp_path) is None
    assert transport.apply({"SKIP_DEFAULT_XML": "1"}, cwd=tmp_path) is not None


def test_apply_sets_the_profile_and_children_keep_the_link(tmp_path):
    """A fresh environment gets the profile and SYSTEM_DEFAULT; a child that applies again
    keeps the link its parent chose (here an interface and a peer).

    Catches: a node's own ``apply`` in main replacing the launcher's multi-host profile
    by the loopback one."""
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    link = transport.Link("10.0.0.5", ("10.0.0.6",))
    path = transport.apply(env, link, cwd=tmp_path)
    assert env[transport.PROFILE_ENV] == str(path) == env[transport.OURS_ENV]
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    child = dict(env)
    assert transport.apply(child, cwd=tmp_path) == path
    assert "10.0.0.6" in path.read_text()


def test_dds_env_carries_the_profile_unless_the_user_has_one(monkeypatch):
    from space_docking.run import dds_env
    monkeypatch.delenv(transport.PROFILE_ENV, raising=False)
    monkeypatch.delenv(transport.OURS_ENV, raising=False)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env = dds_env(55)
    assert "127.0.0.1" in open(env[transport.PROFILE_ENV]).read()
    monkeypatch.setenv(transport.PROFILE_ENV, "/home/me/mine.xml")
    assert dds_env(55)[transport.PROFILE_ENV] == "/home/me/mine.xml"


@pytest.mark.parametrize("iface, peers, match", [
    ("10.0.0", None, "--interface '10.0.0': expected an IPv4 address"),
    ("239.255.0.1", None, "--interface '239.255.0.1': expected a unicast address"),
    ("10.0.0.5", "10.0.0.6,host", "--peers 'host': expected an IPv4 address"),
    (None, "10.0.0.6", "--peers: needs --interface"),
])
def test_bad_link_arguments_name_the_option(iface, peers, match):
    with pytest.raises(ConfigError, match=match):
        transport.link_from_args(iface, peers)


USER_TOOL = r"""
import json, sys, time
import rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import String
rclpy.init(args=None)  # a process of its own, written as a user writes a tool
node = rclpy.create_node("users_own_tool")
states = []
node.create_subscription(JointState, "/space_robot/joint_states", lambda m: states.append(1),
                         qos_profile_sensor_data)
cmd = node.create_publisher(JointState, "/space_robot/effort_command", 10)
note = node.create_publisher(String, "/space_robot/user_note", 10)
deadline = time.monotonic() + float(sys.argv[1])
while time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
    note.publish(String(data="hello"))
    if len(states) > 20 and cmd.get_subscription_count() and note.get_subscription_count():
        break
for _ in range(10):  # the stack's side has matched us: these reach it
    note.publish(String(data="hello"))
    rclpy.spin_once(node, timeout_sec=0.05)
print(json.dumps({"states": len(states), "plant_matched": cmd.get_subscription_count(),
                  "nodes": sorted(node.get_node_names())}))
"""


@pytest.mark.slow
def test_a_users_own_tool_without_the_profile_still_talks_to_the_stack(ros_context, ros_domain,
                                                                         tmp_path):
    """A plain rclpy process with default settings (LOCALHOST, no profile: as ``ros2 topic``,
    RViz or a Foxglove bridge run) discovers the plant started the stack's way, reads its
    joint_states, matches its effort_command subscription, and what it publishes reaches a
    node of the stack's profile.

    Catches: a profile that stops listening on 127.0.0.1 for unicast discovery, or a
    maxInitialPeersRange too small to find the stack's participants."""
    import rclpy
    from std_msgs.msg import String

    from space_docking.run import dds_env, node_command, overrides_file, realtime_overrides
    from space_docking.scenario import load_scenario
    sc = load_scenario("space_robot_control1")
    ov = realtime_overrides(sc, None, {"plant_simulator": {"duration": 30.0,
                                                           "thread_priority": 0}})
    extra = overrides_file(tmp_path / "ov.yaml", sc, {"plant_simulator": ov["plant_simulator"]})
    env = dds_env(ros_domain)
    assert env.get(transport.OURS_ENV), "the stack's profile is not applied in this session"
    plant = subprocess.Popen(node_command(sc, "plant_simulator", [extra]), env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    heard = []
    node = rclpy.create_node("stack_side", context=ros_context)
    node.create_subscription(String, "/space_robot/user_note", lambda m: heard.append(m.data),
                             10)
    from space_docking.nodes.common import make_executor
    ex = make_executor(ros_context)
    ex.add_node(node)
    script = tmp_path / "tool.py"
    script.write_text(USER_TOOL)
    try:
        tool = subprocess.Popen([sys.executable, str(script), "20"], stdout=subprocess.PIPE,
                                text=True, env=_plain_env(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                                                          ROS_DOMAIN_ID=str(ros_domain)))
        deadline = time.monotonic() + 40
        while tool.poll() is None and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        out, _ = tool.communicate(timeout=10)
        end = time.monotonic() + 1.0
        while not heard and time.monotonic() < end:  # what was in flight when it exited
            ex.spin_once(timeout_sec=0.05)
        seen = json.loads(out.strip().splitlines()[-1])
    finally:
        for p in (plant,):
            p.terminate()
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        node.destroy_node()
    assert seen["states"] > 20, seen
    assert seen["plant_matched"] >= 1, seen
    assert "plant_simulator" in seen["nodes"], seen
    assert "hello" in heard
