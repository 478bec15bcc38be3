"""Where a node's time goes inside the lockstep loop: CPU time per call of its hot
functions, measured in the running process (the figures of README, "Performance").

``python -m space_docking.loopprofile plant_simulator|apm_control1|apm_control2 ARGS``
starts that node with ``ARGS`` (its ``--ros-args ...``) and, at exit, prints one line
per wrapped function to stderr::

    LOOPPROFILE {"name": ..., "calls": n, "cpu_us_per_call": x}

CPU time is ``time.thread_time`` (the node's executor thread), so a loaded machine moves
it less than wall time. The wrappers cost about 1 µs per call. ``space-docking bench
--profile-loop`` runs the docking loop this way and prints the table.
"""
from __future__ import annotations

import atexit
import json
import sys
import time
from collections import defaultdict
from typing import Any

PREFIX = "LOOPPROFILE "

_acc: dict[str, list] = defaultdict(lambda: [0, 0.0])


def wrap(owner: Any, attr: str, name: str | None = None) -> None:
    """Replace ``owner.attr`` by a wrapper that adds its CPU time to ``name``."""
    fn = getattr(owner, attr)
    label = name or attr

    def timed(*args, **kwargs):
        c0 = time.thread_time()
        try:
            return fn(*args, **kwargs)
        finally:
            entry = _acc[label]
            entry[0] += 1
            entry[1] += time.thread_time() - c0

    setattr(owner, attr, timed)


def results() -> list[dict[str, Any]]:
    return [{"name": k, "calls": n, "cpu_us_per_call": 1e6 * t / n}
            for k, (n, t) in sorted(_acc.items(), key=lambda kv: -kv[1][1]) if n]


def _dump() -> None:
    for r in results():
        print(PREFIX + json.dumps(r), file=sys.stderr, flush=True)


def _plant():
    import rclpy.publisher
    from space_docking.nodes import plant_simulator as ps
    wrap(ps.PlantSimulator, "_on_command_bytes", "plant: command callback (all)")
    wrap(ps, "check_command", "plant: check_command")
    wrap(ps, "plant_step_lists", "plant: RK4 step (plant_step_lists)")
    wrap(ps, "plant_step", "plant: RK4 step (plant_step)")
    wrap(ps.PlantSimulator, "_publish_state", "plant: _publish_state (all topics)")
    wrap(rclpy.publisher.Publisher, "publish", "plant: one publish()")
    return ps.main


def _controller(law: str):
    import rclpy.publisher
    from space_docking.nodes import apm_controller, controller
    base = controller.ControllerNode
    wrap(base, "_on_state_bytes", f"{law}: state callback (all)")
    wrap(base, "_take_odom", f"{law}: base/odom taken (a free flyer; all)")
    wrap(base, "_on_state", f"{law}: state and base paired: law, command, internals")
    wrap(rclpy.publisher.Publisher, "publish", f"{law}: one publish()")
    init = base.__init__

    def __init__(self, *args, **kwargs):
        init(self, *args, **kwargs)
        wrap(self, "law", f"{law}: law (effort only; internals after the command)")

    base.__init__ = __init__
    return {"apm_control0": apm_controller.main_control0,
            "apm_control1": apm_controller.main_control1,
            "apm_control2": apm_controller.main_control2}[law]


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in ("plant_simulator", "apm_control0", "apm_control1",
                                   "apm_control2"):
        print("usage: python -m space_docking.loopprofile "
              "{plant_simulator,apm_control0,apm_control1,apm_control2} --ros-args ...",
              file=sys.stderr)
        sys.exit(2)
    node = argv.pop(0)
    entry = _plant() if node == "plant_simulator" else _controller(node)
    atexit.register(_dump)
    sys.argv = [node] + argv
    entry()


if __name__ == "__main__":
    main()
