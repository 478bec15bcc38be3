"""``apm_control1`` and ``apm_control2``: the APM docking laws as controller nodes.

Parameters: the law's gains, ``target.pose`` and (control 2) the speed schedule,
see :mod:`space_docking.control.apm`; and the controller's own ``model.*``, by
default the same YAML values as the plant's (``/**:`` in the params file).
"""
from __future__ import annotations

import sys

from space_docking.nodes.common import spin_node
from space_docking.nodes.controller import ControllerNode


class ApmControl1(ControllerNode):
    law_name = "apm_control1"


class ApmControl2(ControllerNode):
    law_name = "apm_control2"


class ApmControl0(ControllerNode):
    law_name = "apm_control0"


class JointHold(ControllerNode):
    """``joint_hold``: PD on the actuated joints (:mod:`space_docking.control.hold`)."""

    law_name = "joint_hold"


def main_joint_hold(args=None) -> None:
    sys.exit(spin_node(JointHold, args))


def main_control1(args=None) -> None:
    sys.exit(spin_node(ApmControl1, args))


def main_control2(args=None) -> None:
    sys.exit(spin_node(ApmControl2, args))


def main_control0(args=None) -> None:
    sys.exit(spin_node(ApmControl0, args))


if __name__ == "__main__":
    main_control1()
