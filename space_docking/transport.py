"""The DDS transport the stack gives its own processes: loopback only, or one named interface.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` keeps *our* discovery traffic on
loopback, but in these wheels (rmw_fastrtps 8.4, Fast DDS 2.14) it also makes rmw
add a UDPv4 transport without an interface allow-list: every node binds its UDP
sockets on all interfaces, and a participant elsewhere that names this host as a
static peer discovers the nodes and reaches their subscribers (measured with a
network namespace, ``test/test_transport_netns.py``).

What this module does instead, for every process the stack starts (nodes, launch,
the demo, the bench, the tests; a node started on its own applies it in ``main``
before ``rclpy.init``):

- writes a Fast DDS XML profile: built-in transports off, one UDPv4 transport whose
  interface allow-list is 127.0.0.1 (or, across hosts, the one ``--interface``),
  shared memory beside it (same-host data; ``SPACE_DOCKING_DDS_SHM=0`` turns it
  off), participant discovery by unicast to 127.0.0.1 (or to the interface itself
  and the named ``--peers``), no multicast locator at all;
- points ``FASTRTPS_DEFAULT_PROFILES_FILE`` at it (the only name Fast DDS 2.14
  reads; ``FASTDDS_DEFAULT_PROFILES_FILE`` is Fast DDS 3's, set too so an upgrade
  keeps working);
- sets ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``: with LOCALHOST or SUBNET,
  rmw appends its own transports and peers to the profile's, which would reopen
  every interface.

A user's own choice wins, untouched (:func:`decide` says why): their own
``FASTRTPS_DEFAULT_PROFILES_FILE`` or a ``DEFAULT_FASTRTPS_PROFILES.xml`` in the
working directory, an RMW other than Fast DDS, ``ROS_AUTOMATIC_DISCOVERY_RANGE``
set to SUBNET, OFF or SYSTEM_DEFAULT, ``ROS_STATIC_PEERS`` set, or
``SPACE_DOCKING_DDS_PROFILE=off``. Then the loopback-only guarantee is theirs to
make. Processes without the profile (``ros2 topic echo``, RViz, a user's rclpy node,
all on LOCALHOST) still talk to the stack's nodes: they announce to and listen on
127.0.0.1 too (``test/test_transport.py``).

No rclpy import here: the environment must be right before rclpy loads rmw.
"""
from __future__ import annotations

import hashlib
import ipaddress
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import MutableMapping, Sequence
from xml.sax.saxutils import escape

from space_docking.errors import ConfigError

PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
"""What Fast DDS 2.14 reads (``strings libfastrtps.so.2.14.5``: no FASTDDS_DEFAULT_PROFILES_FILE)."""
PROFILE_ENV_V3 = "FASTDDS_DEFAULT_PROFILES_FILE"
OURS_ENV = "SPACE_DOCKING_DDS_PROFILE"
"""The profile the stack wrote (so a child knows the profile it inherits is ours), or
``off``: leave DDS settings alone."""
SHM_ENV = "SPACE_DOCKING_DDS_SHM"
"""``0``: no shared-memory transport beside UDP (two network namespaces of one machine
share /dev/shm, so a test of a link between them must turn it off)."""
RANGE_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
LOOPBACK = "127.0.0.1"
MAX_INITIAL_PEERS_RANGE = 32
"""Participants probed per peer address (rmw's LOCALHOST value; Fast DDS's default is 4,
too few for a run's processes plus a user's tools on one host)."""


INITIAL_ANNOUNCEMENTS = 20
ANNOUNCEMENT_PERIOD_NS = 100_000_000
"""A new participant announces itself this many times at this period [ns] (Fast DDS's
default: 5 at 0.1 s), then every 3 s. A run's processes start within a second or two of
each other; one whose 0.5 s of announcements all went out before a peer listened was found
only at the next 3 s announcement (seen as a launch taking 3 s longer, 1 run in 12)."""

HEARTBEAT_PERIOD_NS = 100_000_000
"""Reliable writers' heartbeat period [ns] (Fast DDS's default: 3 s). A reader learns of a
lost sample from the next heartbeat: across a link that drops packets the default
stalled a lockstep run for ~3 s per loss; 0.1 s bounds the stall."""


@dataclass(frozen=True)
class Link:
    """Where DDS may talk: the one local interface address and the unicast peers."""

    interface: str = LOOPBACK
    peers: tuple[str, ...] = ()
    shm: bool = True

    @property
    def loopback(self) -> bool:
        return self.interface == LOOPBACK and not self.peers

    def announce_to(self) -> list[str]:
        """Initial peers: this interface (the other processes on this host) and the peers."""
        out = [self.interface]
        for p in self.peers:
            if p not in out:
                out.append(p)
        return out


def _ipv4(text: str, what: str) -> str:
    try:
        addr = ipaddress.IPv4Address(text.strip())
    except ValueError:
        raise ConfigError(f"{what} {text!r}: expected an IPv4 address such as "
                          "192.168.1.20") from None
    if addr.is_multicast or addr.is_unspecified:
        raise ConfigError(f"{what} {text!r}: expected a unicast address (no multicast, "
                          "not 0.0.0.0)")
    return str(addr)


def link_from_args(interface: str | None, peers: str | Sequence[str] | None,
                   shm: bool | None = None) -> Link:
    """A :class:`Link` from ``--interface ADDR`` and ``--peers ADDR[,ADDR]`` (validated)."""
    if isinstance(peers, str):
        peers = [p for p in peers.split(",") if p.strip()]
    peers = tuple(_ipv4(p, "--peers") for p in (peers or ()))
    iface = _ipv4(interface, "--interface") if interface else LOOPBACK
    if peers and iface == LOOPBACK:
        raise ConfigError("--peers: needs --interface ADDR, the address of this host that "
                          "the peers reach (loopback reaches no other host)")
    if shm is None:
        shm = os.environ.get(SHM_ENV, "1") != "0"
    return Link(iface, peers, shm)


def profile_xml(link: Link = Link()) -> str:
    """The Fast DDS 2.14 XML profile for ``link`` (the default participant profile)."""
    udp = "space_docking_udp"
    shm = "space_docking_shm"
    peers = "\n".join(
        f"            <locator><udpv4><address>{escape(a)}</address></udpv4></locator>"
        for a in link.announce_to())
    shm_desc = (f"""
      <transport_descriptor>
        <transport_id>{shm}</transport_id>
        <type>SHM</type>
      </transport_descriptor>""" if link.shm else "")
    shm_use = f"\n          <transport_id>{shm}</transport_id>" if link.shm else ""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- Written by space_docking.transport: DDS on {escape(link.interface)} only,
     discovery by unicast to {escape(", ".join(link.announce_to()))}, no multicast. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>{udp}</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>{MAX_INITIAL_PEERS_RANGE}</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>{escape(link.interface)}</address>
        </interfaceWhiteList>
      </transport_descriptor>{shm_desc}
    </transport_descriptors>
    <participant profile_name="space_docking" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>{udp}</transport_id>{shm_use}
        </userTransports>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>{INITIAL_ANNOUNCEMENTS}</count>
              <period><sec>0</sec><nanosec>{ANNOUNCEMENT_PERIOD_NS}</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>{escape(link.interface)}</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
{peers}
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="space_docking_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>{HEARTBEAT_PERIOD_NS}</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
"""


def profile_dir() -> Path:
    """A folder of this user's own for the profiles (content-named, so never rewritten)."""
    base = os.environ.get("XDG_RUNTIME_DIR") or tempfile.gettempdir()
    d = Path(base) / f"space_docking-{os.getuid()}"
    d.mkdir(mode=0o700, parents=True, exist_ok=True)
    return d


def write_profile(link: Link = Link(), directory: Path | None = None) -> Path:
    """Write the profile of ``link`` (once; the name is a hash of the text) and return its path."""
    text = profile_xml(link)
    name = f"fastdds_{hashlib.sha256(text.encode()).hexdigest()[:16]}.xml"
    path = Path(directory or profile_dir()) / name
    if not path.exists() or path.read_text() != text:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return path


def decide(env: MutableMapping[str, str], cwd: Path | None = None) -> str | None:
    """None when the stack may set its profile in ``env``, else why not (the user's choice)."""
    ours = env.get(OURS_ENV, "")
    if ours.lower() == "off":
        return f"{OURS_ENV}=off"
    rmw = env.get("RMW_IMPLEMENTATION", "")
    if rmw and rmw != "rmw_fastrtps_cpp":
        return f"RMW_IMPLEMENTATION={rmw} (the profile is Fast DDS's)"
    current = env.get(PROFILE_ENV, "")
    inherited = bool(current) and current == ours
    if current and not inherited:
        return f"{PROFILE_ENV}={current} (your own profile)"
    if not inherited:
        default_xml = Path(cwd or os.getcwd()) / "DEFAULT_FASTRTPS_PROFILES.xml"
        if not env.get("SKIP_DEFAULT_XML") and default_xml.exists():
            return f"{default_xml} (your own profile)"
        rng = env.get(RANGE_ENV, "")
        if rng and rng != "LOCALHOST":
            return f"{RANGE_ENV}={rng}"
        if env.get("ROS_STATIC_PEERS"):
            return "ROS_STATIC_PEERS is set (your own peers: use --interface/--peers with the " \
                   "stack's profile)"
    return None


def apply(env: MutableMapping[str, str] | None = None, link: Link | None = None,
          cwd: Path | None = None) -> Path | None:
    """Point ``env`` (default: this process's environment) at the stack's profile.

    Returns the profile's path, or None when :func:`decide` leaves the user's settings
    alone. Call before ``rclpy.init`` (rmw reads the environment when the context
    creates its participant). ``link`` None: loopback, or the link a parent process
    already chose (an inherited profile of ours is kept).
    """
    env = os.environ if env is None else env
    if decide(env, cwd) is not None:
        return None
    current = env.get(PROFILE_ENV, "")
    if link is None and current and current == env.get(OURS_ENV) and Path(current).exists():
        path = Path(current)
    else:
        path = write_profile(link if link is not None else link_from_args(None, None))
    env[PROFILE_ENV] = str(path)
    env[PROFILE_ENV_V3] = str(path)
    env[OURS_ENV] = str(path)
    env[RANGE_ENV] = "SYSTEM_DEFAULT"
    return path


def describe(env: MutableMapping[str, str] | None = None) -> str:
    """One line for logs: which transport settings a process will run with."""
    env = os.environ if env is None else env
    ours = env.get(OURS_ENV, "")
    if ours and env.get(PROFILE_ENV) == ours:
        return f"DDS transport: space_docking profile {ours}"
    why = decide(env)
    return f"DDS transport: your own settings ({why})" if why else \
        "DDS transport: space_docking profile not applied yet"


if __name__ == "__main__":  # python -m space_docking.transport: print the loopback profile
    print(profile_xml(), end="")
