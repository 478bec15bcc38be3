"""Where the plant's commands come from: only the expected controller's are applied.

The stack's controllers name themselves in ``header.frame_id`` of each ``effort_command``;
with ``expected_controller`` set (``launch`` sets it), a command naming another node is
rejected and counted as ``foreign_publisher``, and every other publisher that the graph
shows on ``effort_command`` (node, namespace, endpoint GID) is logged once and reported.
A controller switch hands the check to the controller it activates. Without DDS Security
this is a guard against mistakes and stray nodes, not authentication: a name can be forged.

:class:`CommandOrigin` is a part of :class:`~space_docking.nodes.plant_simulator.PlantSimulator`
(a mixin): it uses the node's ``counts``, ``rejected``, ``switches``, ``foreign``,
``_expected``, ``_run_controllers``, ``_command_wire``, ``_command_topic``,
``_graph_checked``, ``_reject`` and ``_on_command``.
"""
from __future__ import annotations

from space_docking.nodes.wire import WireError


class CommandOrigin:
    """The origin check of the plant's commands (module docstring)."""

    def _on_command_bytes(self, data: bytes) -> None:
        try:
            msg = self._command_wire.decode(data)
        except WireError as err:
            self.counts["received"] += 1
            self._reject("undecodable", str(err), self.rejected)
            return
        if self._expected and msg.frame_id != self._expected:
            self.counts["received"] += 1
            self._reject("foreign_publisher", f"header.frame_id {msg.frame_id!r} names no "
                         f"expected controller ({self._expected})", self.rejected)
            return
        self._on_command(msg.sec, msg.nanosec, msg.name, msg.effort)

    def expect_controller(self, node: str) -> None:
        """A switch hands the plant to ``node`` (relative to the plant's namespace): from now
        on its commands are applied, the previous controller's rejected (plant_switch)."""
        if self._expected:
            self._expected = f"{self.get_namespace().rstrip('/')}/{node}"
            self._run_controllers.add(self._expected)

    def _check_publishers(self, now: float) -> None:
        """Every publisher on effort_command other than the expected controller (or one a
        switch will hand the plant to), once each (the graph: node name, namespace, endpoint
        GID), logged and reported."""
        if not self._expected or now - self._graph_checked < 1.0:
            return
        self._graph_checked = now
        ns_plant = self.get_namespace().rstrip("/")
        allowed = self._run_controllers | {f"{ns_plant}/{n}"
                                           for n in self.switches.controllers()}
        for info in self.get_publishers_info_by_topic(self._command_topic):
            ns = info.node_namespace.rstrip("/")
            node = f"{ns}/{info.node_name}"
            if node in allowed:
                continue
            gid = bytes(info.endpoint_gid).hex()
            if gid not in self.foreign:
                self.foreign[gid] = node
                self.get_logger().warning(
                    f"a publisher on effort_command other than {self._expected}: node {node} "
                    f"(endpoint {gid[:16]}...); its commands are rejected (foreign_publisher)")
