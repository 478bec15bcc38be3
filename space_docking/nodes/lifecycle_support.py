"""Managed controllers: what the lifecycle nodes share, and a client for their services.

Every controller node is an ``rclpy.lifecycle.LifecycleNode`` (see
:class:`space_docking.nodes.controller.ControllerNode`) with the standard services
``<node>/change_state``, ``<node>/get_state``, ``<node>/get_available_transitions``.
:func:`guard_change_state` keeps a request for a transition the current state does not
have (``activate`` while unconfigured) from raising inside the executor: it is answered
``success: false`` and logged, and the node goes on in its state.

:class:`LifecycleClient` drives a node through those services (``space-docking lifecycle``,
``space-docking launch`` when it manages the controllers, the tests).
"""
from __future__ import annotations

import time

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState

from space_docking.errors import SpaceDockingError
from space_docking.sim.config import AUTOSTART_SPEC  # noqa: F401 - the one declaration

TRANSITIONS = {"configure": Transition.TRANSITION_CONFIGURE,
               "cleanup": Transition.TRANSITION_CLEANUP,
               "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE,
               "shutdown": None}  # shutdown: the one that starts from the current state
SHUTDOWN_IDS = {"unconfigured": Transition.TRANSITION_UNCONFIGURED_SHUTDOWN,
                "inactive": Transition.TRANSITION_INACTIVE_SHUTDOWN,
                "active": Transition.TRANSITION_ACTIVE_SHUTDOWN}


def guard_change_state(node) -> None:
    """Answer an impossible transition with ``success: false`` instead of an exception."""
    srv = getattr(node, "_service_change_state", None)
    if srv is None:
        return
    inner = srv.callback

    def change_state(request, response):
        try:
            return inner(request, response)
        except Exception as err:  # noqa: BLE001 - rcl's RCLError: no such transition here
            label = request.transition.label or str(request.transition.id)
            node.get_logger().warning(
                f"transition '{label}' refused in state "
                f"'{node._state_machine.current_state[1]}': {str(err).splitlines()[0]}")
            response.success = False
            return response

    srv.callback = change_state


class LifecycleClient:
    """Get and change the state of lifecycle node ``target`` (a fully qualified name)."""

    def __init__(self, node, target: str):
        self.node = node
        self.target = target.rstrip("/")
        self.get = node.create_client(GetState, f"{self.target}/get_state")
        self.change = node.create_client(ChangeState, f"{self.target}/change_state")
        self.available = node.create_client(GetAvailableTransitions,
                                            f"{self.target}/get_available_transitions")

    def _call(self, client, request, executor, timeout: float):
        end = time.monotonic() + timeout
        while not client.service_is_ready():
            if time.monotonic() > end:
                raise SpaceDockingError(f"no lifecycle node '{self.target}' answers "
                                        f"({client.srv_name} not available within {timeout:g} s)")
            executor.spin_once(timeout_sec=0.05)
        fut = client.call_async(request)
        while not fut.done():
            if time.monotonic() > end:
                raise SpaceDockingError(f"'{self.target}' did not answer {client.srv_name} "
                                        f"within {timeout:g} s")
            executor.spin_once(timeout_sec=0.05)
        return fut.result()

    def state(self, executor, timeout: float = 10.0) -> str:
        return self._call(self.get, GetState.Request(), executor, timeout).current_state.label

    def transitions(self, executor, timeout: float = 10.0) -> list[str]:
        res = self._call(self.available, GetAvailableTransitions.Request(), executor, timeout)
        return [t.transition.label for t in res.available_transitions]

    def transition(self, name: str, executor, timeout: float = 10.0) -> bool:
        """Ask for transition ``name`` (configure, activate, ...); whether it succeeded."""
        if name not in TRANSITIONS:
            raise SpaceDockingError(f"transition {name!r}: expected one of "
                                    + ", ".join(TRANSITIONS))
        req = ChangeState.Request()
        if name == "shutdown":
            req.transition.id = SHUTDOWN_IDS.get(self.state(executor, timeout),
                                                 Transition.TRANSITION_ACTIVE_SHUTDOWN)
        else:
            req.transition.id = TRANSITIONS[name]
        return bool(self._call(self.change, req, executor, timeout).success)


__all__ = ["guard_change_state", "LifecycleClient", "TRANSITIONS"]


def cmd_lifecycle(args) -> int:
    """``space-docking lifecycle NODE [TRANSITION]``: show or change a node's state.

    Prints ``NODE: STATE (transitions: ...)``; with TRANSITION, asks for it and prints the
    new state. Exit 0 when the transition succeeded (or none was asked), 1 when it was
    refused or the node does not answer.
    """
    import os

    import rclpy
    from rclpy.context import Context

    from space_docking.nodes.common import make_executor

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    target = args.node if args.node.startswith("/") else "/" + args.node
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node(f"space_docking_lifecycle_{os.getpid()}", context=ctx)
        ex = make_executor(ctx)
        ex.add_node(node)
        client = LifecycleClient(node, target)
        before = client.state(ex, args.timeout)
        if not args.transition:
            print(f"{target}: {before} (transitions: "
                  f"{', '.join(client.transitions(ex, args.timeout)) or 'none'})")
            return 0
        ok = client.transition(args.transition, ex, args.timeout)
        after = client.state(ex, args.timeout) if args.transition != "shutdown" or not ok \
            else "finalized"
        print(f"{target}: {args.transition} {'done' if ok else 'refused'}: {before} -> {after}")
        return 0 if ok else 1
    finally:
        ctx.try_shutdown()
