"""Shared fixtures: every test that touches DDS gets its own rclpy Context and domain.

DDS stays on loopback: ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` is set for the
whole session (before rclpy loads) and each test picks a ``ROS_DOMAIN_ID`` of its
own, so tests never hear each other or any other run on the machine. The stack's
loopback-only transport (:mod:`space_docking.transport`) is applied for the session too,
unless the environment already has DDS settings of its own.
"""
import itertools
import os
import signal

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

# A suite started as a shell's background job (`make test &` in a script) inherits SIGINT
# ignored, and every command a test starts would inherit that too: the Ctrl-C tests
# (a launcher's, a campaign's stop) would then test nothing but the ignore. A handler
# here is reset to the default in each child at exec.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
os.environ.setdefault("MPLBACKEND", "Agg")

from space_docking import transport  # noqa: E402

# The stack's loopback-only transport for the test process (in-process contexts) and,
# through ``ros_env``, for every child; a user's own DDS settings are left alone.
transport.apply()

import pytest  # noqa: E402

_domains = itertools.count()


def _next_domain() -> int:
    # 100 domains starting at 120, spread by pid so parallel suites do not collide.
    return 120 + (os.getpid() * 7 + next(_domains)) % 100


@pytest.fixture
def ros_domain():
    """A fresh ROS_DOMAIN_ID for this test (for subprocesses, pass ``ros_env``)."""
    return _next_domain()


@pytest.fixture
def ros_env(ros_domain):
    """Environment for child processes: loopback discovery and this test's domain."""
    env = dict(os.environ)
    if not env.get(transport.OURS_ENV):
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(ros_domain)
    return env


@pytest.fixture
def ros_context(ros_domain):
    """An initialised rclpy Context on this test's own domain, shut down afterwards."""
    rclpy = pytest.importorskip("rclpy")
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    try:
        yield ctx
    finally:
        ctx.try_shutdown()
