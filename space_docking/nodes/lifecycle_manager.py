"""lifecycle_manager: configure, then activate, the controllers of a launch.

``python -m space_docking.nodes.lifecycle_manager [--timeout S] NODE...`` (fully qualified
names). ``space-docking launch`` starts the scenario's controllers with ``autostart: false``
and this process beside them (the same domain and transport as the other nodes): for each
node in order it waits for its ``change_state`` service and asks for ``configure``, then
``activate`` (:class:`~space_docking.nodes.lifecycle_support.LifecycleClient`'s services),
each within ``--timeout`` seconds of wall time; a request left unanswered for
:data:`RETRY` is checked with ``get_state`` and asked again (a server can drop an answer to
a client it has not discovered yet, and a node busy with a long configure answers none
until it is done); a retried request that is refused counts as done when the node is then
in the goal state (the first request did it). It prints one line per node reaching
``active`` and exits 0; a refused transition prints ``lifecycle: NODE: TRANSITION
refused`` and exits 2 (the node's own log says why: its configure validates the
parameters), no answer within
the timeout ``lifecycle: NODE: TRANSITION: no answer ...`` and exits 1. The launcher turns
that last line into its error (:func:`failure_of`).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

EXIT_REFUSED = 2
EXIT_NO_ANSWER = 1
TIMEOUT = 30.0  # [s] wall time for each transition (discovery included)
PREFIX = "lifecycle: "


GOAL = {"configure": "inactive", "activate": "active"}
RETRY = 1.0  # [s] wall time before an unanswered request is given up and asked again


def _ask(client, request, executor, deadline: float):
    """One call: the answer, or None when none came within :data:`RETRY` (a server that
    answers before it has discovered this client's reply reader drops the answer, seen over
    slow links). Raises SpaceDockingError when the service is not there by ``deadline``."""
    from space_docking.errors import SpaceDockingError
    while not client.service_is_ready():
        if time.monotonic() > deadline:
            raise SpaceDockingError(f"{client.srv_name} not available")
        executor.spin_once(timeout_sec=0.05)
    fut = client.call_async(request)
    end = min(deadline, time.monotonic() + RETRY)
    while not fut.done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    if fut.done():
        return fut.result()
    client.remove_pending_request(fut)
    return None


def transition(client, name: str, executor, timeout: float) -> bool:
    """``name`` (configure, activate) through ``change_state``; an unanswered request is
    checked with ``get_state`` (done if the node is in the goal state) and asked again, all
    within ``timeout``. Whether it succeeded; SpaceDockingError when nothing answered."""
    from lifecycle_msgs.srv import ChangeState, GetState

    from space_docking.errors import SpaceDockingError
    from space_docking.nodes.lifecycle_support import TRANSITIONS
    deadline = time.monotonic() + timeout
    req = ChangeState.Request()
    req.transition.id = TRANSITIONS[name]
    unanswered = False
    while time.monotonic() < deadline:
        res = _ask(client.change, req, executor, deadline)
        if res is not None and (res.success or not unanswered):
            return bool(res.success)
        # unanswered, or refused after an unanswered request, which may have been under way
        # (a configure that took longer than RETRY: the node then refused the second one)
        unanswered = True
        label = _settled_state(client.get, GetState.Request(), executor, deadline)
        if label == GOAL[name]:
            return True
        if res is not None and label is not None:
            return False  # refused, and the first request did not do it either
    raise SpaceDockingError(f"no answer within {timeout:g} s")


PRIMARY = ("unconfigured", "inactive", "active", "finalized")


def _settled_state(get, request, executor, deadline: float) -> str | None:
    """The node's state once it is a primary one (not mid-transition), asked through
    ``get_state``; None when none came by ``deadline``."""
    while time.monotonic() < deadline:
        state = _ask(get, request, executor, deadline)
        if state is not None and state.current_state.label in PRIMARY:
            return state.current_state.label
        if state is not None:
            executor.spin_once(timeout_sec=0.05)  # mid-transition: ask again shortly
    return None


def drive(node, executor, targets: list[str], timeout: float = TIMEOUT,
          transitions: tuple[str, ...] = ("configure", "activate"),
          say=print) -> tuple[int, str]:
    """Take every node of ``targets`` through ``transitions``; ``(exit code, line)``: 0 and
    '' when all succeeded, else the first failure."""
    from space_docking.errors import SpaceDockingError
    from space_docking.nodes.lifecycle_support import LifecycleClient
    for target in targets:
        client = LifecycleClient(node, target)
        t0 = time.monotonic()
        for tr in transitions:
            try:
                ok = transition(client, tr, executor, timeout)
            except SpaceDockingError as err:
                return EXIT_NO_ANSWER, f"{PREFIX}{target}: {tr}: {err}"
            if not ok:
                return EXIT_REFUSED, f"{PREFIX}{target}: {tr} refused"
        say(f"{PREFIX}{target}: active ({(time.monotonic() - t0) * 1e3:.0f} ms)")
    return 0, ""


def failure_of(line: str) -> tuple[str, str] | None:
    """``(node, transition)`` from the manager's failure line, or None."""
    if not line.startswith(PREFIX):
        return None
    rest = line[len(PREFIX):]
    target, _, what = rest.partition(": ")
    return target, what.split(":")[0].split(" ")[0]


def main(args: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="lifecycle_manager", description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=TIMEOUT)
    ap.add_argument("nodes", nargs="+")
    ns = ap.parse_args(args)
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import ExternalShutdownException

    from space_docking.nodes.common import make_executor
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node(f"lifecycle_manager_{os.getpid()}", context=ctx)
        ex = make_executor(ctx)
        ex.add_node(node)
        code, line = drive(node, ex, ns.nodes, ns.timeout,
                           say=lambda s: print(s, flush=True))
        if code:
            print(line, flush=True)
        return code
    except (KeyboardInterrupt, ExternalShutdownException):  # launch stopping it
        return 130
    finally:
        ctx.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
