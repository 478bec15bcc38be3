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


# ------------------------------------------------ space-docking run NODE --interface --peers
def _profile_addresses(path: str) -> dict[str, list[str]]:
    """The addresses a Fast DDS profile file names, read with ElementTree (not the writer)."""
    root = ET.parse(path).getroot()
    part = root.find(f".//{NS}participant")
    return {
        "transports": [d.find(f"{NS}type").text
                       for d in root.findall(f".//{NS}transport_descriptor")],
        "allow": [a.text for a in root.findall(f".//{NS}interfaceWhiteList/{NS}address")],
        "peers": [a.text for a in part.findall(f".//{NS}initialPeersList//{NS}address")],
        "meta": [a.text for a in
                 part.findall(f".//{NS}metatrafficUnicastLocatorList//{NS}address")],
        "multicast": [a.text for a in
                      part.findall(f".//{NS}metatrafficMulticastLocatorList//{NS}address")],
    }


def _exec_of(pid: int, name: str, timeout: float = 20.0) -> tuple[list[str], dict[str, str]]:
    """The argv and environment process ``pid`` has once it exec'd the console script
    ``name`` (read from /proc: what the kernel handed the node, not what the CLI meant)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            argv = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")[:-1]
            if len(argv) > 1 and os.path.basename(argv[1].decode()) == name:
                raw = open(f"/proc/{pid}/environ", "rb").read().split(b"\0")
                env = dict(item.decode().split("=", 1) for item in raw if b"=" in item)
                return [a.decode() for a in argv], env
        except FileNotFoundError:
            break
        time.sleep(0.05)
    raise AssertionError(f"process {pid} did not become {name} within {timeout} s")


def _udp_sockets(pid: int) -> list[str]:
    """``ADDR:PORT`` of the UDP sockets process ``pid`` holds (what ``ss -uapn`` lists),
    from /proc: its socket inodes looked up in its network namespace's udp and udp6."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = []
    for table in ("udp", "udp6"):
        for row in open(f"/proc/{pid}/net/{table}").read().splitlines()[1:]:
            cols = row.split()
            if cols[9] in inodes:
                addr, port = cols[1].split(":")
                if table == "udp":  # little-endian hex
                    addr = ".".join(str(int(addr[k:k + 2], 16)) for k in (6, 4, 2, 0))
                out.append(f"{addr}:{int(port, 16)}")
    return out


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads /proc")
def test_a_node_binds_udp_on_loopback_only(ros_domain):
    """A node started the stack's way holds UDP sockets on 127.0.0.1 only (what
    docs/security.md has a user check with ``ss -uapn`` during a run): none on 0.0.0.0,
    another interface or IPv6, read from /proc once the node waits for its controller.

    Catches: a profile that keeps Fast DDS's built-in transports (every interface) or an
    allow-list that Fast DDS drops (it then binds nothing, or everything)."""
    from space_docking.scenario import config_dir
    cfg = config_dir()
    proc = subprocess.Popen(
        [sys.executable, "-m", "space_docking.cli", "run", "plant_simulator", "--ros-args",
         "-r", "__ns:=/space_robot", "--params-file", str(cfg / "space_robot.yaml"),
         "--params-file", str(cfg / "space_robot_control1.yaml")],
        env=_plain_env(ROS_DOMAIN_ID=str(ros_domain)),
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        seen = []
        for line in proc.stderr:  # rclpy's log: the participant exists by then
            seen.append(line)
            if "waiting to start" in line:
                break
        sockets = _udp_sockets(proc.pid)
    finally:
        _stop(proc)
    assert any("waiting to start" in ln for ln in seen), "".join(seen)[-2000:]
    assert len(sockets) >= 2, sockets  # discovery and user data at least
    assert all(s.startswith("127.0.0.1:") for s in sockets), sockets


def _stop(proc: subprocess.Popen) -> None:
    """Stop a node started by a test: SIGTERM, then SIGKILL after 10 s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads /proc")
def test_run_hands_the_node_the_link_profile(ros_domain):
    """``space-docking run --interface ADDR --peers P1,P2 NODE --ros-args ...`` (the form of
    docs/several-hosts.md) execs the node with the stack's profile for that link: UDP on
    ADDR only, no built-in transports, unicast announcements to ADDR, P1 and P2 and no
    multicast, shared memory kept, the discovery range left to the profile
    (SYSTEM_DEFAULT); the node's own arguments unchanged, the two options not among them.
    Loopback addresses other than 127.0.0.1 (Fast DDS finds no interface with them, so
    nothing is sent at all): no second host needed.

    Catches: cmd_run ignoring the link (the loopback profile, or no profile, reaching the
    node), losing a peer of the list, or passing --interface to the node's ros args."""
    from space_docking.scenario import config_dir
    cfg = config_dir()
    ros_args = ["--ros-args", "-r", "__ns:=/space_robot",
                "--params-file", str(cfg / "space_robot.yaml"),
                "--params-file", str(cfg / "space_robot_control1.yaml")]
    cli = [sys.executable, "-m", "space_docking.cli"]
    proc = subprocess.Popen(cli + ["run", "--interface", "127.0.0.2", "--peers",
                                   "127.0.0.3,127.0.0.4", "plant_simulator"] + ros_args,
                            env=_plain_env(ROS_DOMAIN_ID=str(ros_domain)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        argv, env = _exec_of(proc.pid, "plant_simulator")
    except AssertionError:
        proc.kill()
        raise AssertionError(proc.communicate(timeout=10)[1][-2000:]) from None
    finally:
        _stop(proc)
    assert argv[2:] == ros_args
    assert env["ROS_DOMAIN_ID"] == str(ros_domain)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    path = env[transport.PROFILE_ENV]
    assert env[transport.OURS_ENV] == env[transport.PROFILE_ENV_V3] == path
    assert _profile_addresses(path) == {
        "transports": ["UDPv4", "SHM"], "allow": ["127.0.0.2"],
        "peers": ["127.0.0.2", "127.0.0.3", "127.0.0.4"], "meta": ["127.0.0.2"],
        "multicast": []}


@pytest.fixture
def cli_environ(monkeypatch):
    """os.environ as a user's shell without DDS settings, restored afterwards (main() and
    cmd_run write the profile's variables into it); os.execv recorded, never called."""
    saved = dict(os.environ)
    for key in list(os.environ):
        if key.startswith(("FASTRTPS_", "FASTDDS_", "SPACE_DOCKING_DDS", "RMW_")) \
                or key in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
            del os.environ[key]
    calls = []
    monkeypatch.setattr(os, "execv",
                        lambda path, argv: calls.append((path, list(argv), dict(os.environ))))
    try:
        yield calls
    finally:
        os.environ.clear()
        os.environ.update(saved)


def test_run_takes_the_link_options_after_the_node_too(cli_environ):
    """``run NODE --interface=ADDR --peers ADDR --ros-args ...``: the options after the
    node's name (before --ros-args) are the CLI's, the rest is the node's.

    Catches: the options after the node left in the node's arguments (an unknown argument
    to rclpy) and the node run on loopback."""
    from space_docking.cli import main
    assert main(["run", "apm_control1", "--interface=10.0.0.5", "--peers", "10.0.0.6",
                 "--ros-args", "-p", "gains.kp:=3.0"]) == 0
    (path, argv, env), = cli_environ
    assert os.path.basename(path) == "apm_control1" and argv[1:] == ["--ros-args", "-p",
                                                                     "gains.kp:=3.0"]
    assert _profile_addresses(env[transport.PROFILE_ENV])["peers"] == ["10.0.0.5", "10.0.0.6"]
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"


@pytest.mark.parametrize("setting, why", [
    ({transport.PROFILE_ENV: "/home/me/mine.xml"},
     "FASTRTPS_DEFAULT_PROFILES_FILE=/home/me/mine.xml (your own profile)"),
    ({"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"},
     "RMW_IMPLEMENTATION=rmw_cyclonedds_cpp (the profile is Fast DDS's)"),
])
def test_run_refuses_a_link_the_users_own_settings_would_override(cli_environ, capsys,
                                                                  setting, why):
    """The user's own profile file or RMW with ``--interface``: one line naming the setting,
    exit 2, no node started, the user's settings untouched.

    Catches: the node started anyway on the user's profile (it would not use the interface
    and peers asked for, and the run would hang waiting for the other host)."""
    from cli_output import one_line
    from space_docking.cli import main
    os.environ.update(setting)
    assert main(["run", "--interface", "10.0.0.5", "--peers", "10.0.0.6", "plant_simulator",
                 "--ros-args", "-r", "__ns:=/space_robot"]) == 2
    line = one_line(capsys)
    assert line == ("space-docking: error: --interface/--peers: the stack's transport "
                    f"profile cannot be applied because of {why}; unset it or put the "
                    "interface and peers in your own profile")
    assert cli_environ == []
    assert transport.OURS_ENV not in os.environ
    assert all(os.environ[k] == v for k, v in setting.items())


def test_launch_refuses_the_link_before_any_process(cli_environ, capsys, monkeypatch, tmp_path):
    """``launch ... --interface`` with the user's own profile: the same line, exit 2, and no
    process started (launch_link runs before the domain lease and the first Popen)."""
    from cli_output import one_line
    from space_docking import run
    from space_docking.cli import main
    started = []
    monkeypatch.setattr(run.subprocess, "Popen", lambda *a, **k: started.append(a))
    os.environ[transport.PROFILE_ENV] = "/home/me/mine.xml"
    assert main(["launch", "space_robot_control1", "--out", str(tmp_path / "o"),
                 "--interface", "10.0.0.5", "--peers", "10.0.0.6"]) == 2
    assert "cannot be applied because of FASTRTPS_DEFAULT_PROFILES_FILE=/home/me/mine.xml" \
        in one_line(capsys)
    assert started == []
