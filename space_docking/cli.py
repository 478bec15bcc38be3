"""The ``space-docking`` command: run nodes and scenarios, report on bags, the demo.

    space-docking simulate SCENARIO --out DIR      in process (sim/ loop), no DDS
    space-docking launch SCENARIO --out DIR        nodes as processes over DDS, bag + report
    space-docking report BAG --out DIR             metrics.json and figures from a bag alone
    space-docking bag repair BAG | bag info BAG    rebuild a cut-short bag / list it
    space-docking demo --out DIR                   the docking study, control 1 vs control 2
    space-docking run NODE [ROS ARGS...]           one node (as `ros2 run space_docking NODE`)
    space-docking scenarios                        the scenarios shipped in config/
    space-docking lifecycle NODE [TRANSITION]      a controller's lifecycle state / change it
    space-docking launch-file SCENARIO             a ROS 2 launch file (ros2 launch) for it

SCENARIO is a path or a name from the package's config folder
(``space_robot_control1``). ``--set NODE.PARAM=VALUE`` overrides a parameter of
one node (VALUE in YAML: ``--set plant_simulator.duration=5.0``).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, Sequence

import yaml

from space_docking.errors import ConfigError, SpaceDockingError

PROG = "space-docking"


def _overrides(items: Sequence[str]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for item in items or ():
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise ConfigError(f"--set {item!r}: expected NODE.PARAM=VALUE, e.g. "
                              "plant_simulator.duration=5.0")
        key, text = item.split("=", 1)
        node, param = key.split(".", 1)
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ConfigError(f"--set {item!r}: VALUE {text!r} is not valid YAML") from None
        out.setdefault(node, {})[param] = value
    return out


def _print_metrics(title: str, metrics: dict) -> None:
    from space_docking.analysis.metrics import summarize
    print(f"{title}: {summarize(metrics)}")


def cmd_simulate(args) -> int:
    from space_docking.run import save_trajectory, simulate_scenario, write_json
    out = Path(args.out)

    def progress(t):
        if args.progress:
            print(f"  t = {t:.1f} s", flush=True)

    res = simulate_scenario(args.scenario, _overrides(args.set), args.controller,
                            progress=progress)
    write_json(out / "metrics.json", res.metrics)
    save_trajectory(out / "trajectory.npz", res.trajectory)
    _print_metrics(res.scenario.name, res.metrics)
    print(f"wrote {out / 'metrics.json'}")
    return 0


def cmd_launch(args) -> int:
    from space_docking.run import launch_scenario, realtime_overrides
    out = Path(args.out)
    overrides = _overrides(args.set)
    if args.realtime:
        overrides = realtime_overrides(args.scenario, args.controller, overrides)
    from space_docking.progress import Progress, parse_progress
    bar: list = []

    def progress(line):  # the plant's "t = 12.0 / 60.0 s": a bar on a terminal
        got = parse_progress(line)
        if got is None:
            print(f"  {line}", flush=True)
            return
        if not bar:
            bar.append(Progress(got[1], "  sim time", "s", stream=sys.stdout))
        bar[0].update(got[0])

    res = launch_scenario(args.scenario, out, overrides, args.controller,
                          record=not args.no_record, domain_id=args.domain_id,
                          progress=progress, keep_cpus_awake=args.keep_cpus_awake)
    if bar:
        bar[0].close()
    if not res.ok:
        raise SpaceDockingError(
            f"plant_simulator exited with code {res.returncodes.get('plant_simulator')}: "
            + _log_error(res.logs.get("plant_simulator")))
    print(f"run over DDS done in {res.wall_time:.1f} s wall; logs in {out / 'logs'}")
    if res.bag is None:
        return 0
    from space_docking.analysis.report import report_bag
    rep = report_bag(res.bag, out)
    _print_metrics(Path(args.scenario).stem, rep.metrics)
    print(f"wrote {out / 'metrics.json'} and {len(rep.figures)} figures")
    return 0


def _log_error(path) -> str:
    from space_docking.run import last_line
    return last_line(path) if path else ""


def cmd_report(args) -> int:
    from space_docking.analysis.report import report_bag
    rep = report_bag(Path(args.bag), Path(args.out))
    _print_metrics(Path(args.bag).name, rep.metrics)
    for note in rep.notes:
        print(f"note: {note}")
    print(f"wrote {Path(args.out) / 'metrics.json'} and {len(rep.figures)} figures")
    return 0


def cmd_bag(args) -> int:
    if args.bag_cmd == "repair":
        from space_docking.bag import repair
        result = repair(Path(args.bag))
        print(result if isinstance(result, str) else _describe(result))
        return 0
    from space_docking.bag import read_bag
    bag = read_bag(Path(args.bag))
    print(_describe(bag))
    return 0


def _describe(obj) -> str:
    if hasattr(obj, "summary"):
        s = obj.summary
        return s() if callable(s) else str(s)
    return str(obj)


def cmd_demo(args) -> int:
    from space_docking.demo import run_demo
    return run_demo(Path(args.out), short=args.short, domain_id=args.domain_id)


def cmd_run(args) -> int:
    from space_docking.run import executable
    cmd = executable(args.node) + list(args.ros_args)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.execv(cmd[0], cmd)
    return 0  # not reached


def cmd_params(args) -> int:
    """The parameters of a node: name, type, default, unit and range, from the specs."""
    from space_docking.control import LAWS
    from space_docking.sim.config import controller_specs, plant_specs
    if getattr(args, "markdown", False):
        return _params_markdown(args)
    if args.node is None:
        raise ConfigError("params: expected a NODE (plant_simulator, ik_trajectory or a "
                          "controller) or --markdown")
    if args.node == "plant_simulator":
        specs = plant_specs(args.model)
    elif args.node in LAWS:
        specs = controller_specs(args.node, args.model)
    elif args.node == "ik_trajectory":
        from space_docking.tracking_run import trajectory_specs
        specs = trajectory_specs(args.model if args.model != "space_robot" else "elbow_2dof")
    else:
        raise ConfigError(f"node {args.node!r}: expected plant_simulator, ik_trajectory or one "
                          "of " + ", ".join(LAWS))
    from space_docking.params import REQUIRED
    print("| parameter | type | default | description |\n|---|---|---|---|")
    for sp in specs:
        default = "(required)" if sp.default is REQUIRED else repr(sp.default)
        print(f"| `{sp.name}` | {sp.type} | {default} | {sp.doc()} |")
    return 0


def _params_markdown(args) -> int:
    """``params --markdown [--out FILE]``: every node's and model's table (docs/parameters.md)."""
    from space_docking.paramdoc import page
    text = page()
    if args.out is None:
        print(text, end="")
        return 0
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(f"wrote {out}")
    return 0


def cmd_scenarios(args) -> int:
    from space_docking.scenario import config_dir, load_scenario
    for path in sorted(config_dir().glob("*.yaml")):
        try:
            sc = load_scenario(path)
        except ConfigError:
            continue  # a plain params file (a model), not a scenario
        print(f"{path.stem:32s} {sc.settings['description']}")
    return 0


def _delegate(module: str, func: str, args) -> int:
    import importlib
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as err:
        if err.name == module:
            raise SpaceDockingError(f"'{args.cmd}' is not available in this version") from None
        raise
    return getattr(mod, func)(args)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    sub = p.add_subparsers(dest="cmd", required=True, metavar="COMMAND")

    def scenario_args(sp):
        sp.add_argument("scenario", help="scenario file or name in config/")
        sp.add_argument("--out", required=True, help="output folder")
        sp.add_argument("--controller", help="controller executable to use instead of the "
                        "scenario's")
        sp.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="override one parameter of one node")

    sp = sub.add_parser("simulate", help="run a scenario in process (no DDS)")
    scenario_args(sp)
    sp.add_argument("--progress", action="store_true", help="print sim time as it goes")
    sp.set_defaults(func=cmd_simulate)

    sp = sub.add_parser("launch", help="run a scenario's nodes as processes over DDS")
    scenario_args(sp)
    sp.add_argument("--no-record", action="store_true", help="record no bag")
    sp.add_argument("--realtime", action="store_true", help="plant on a wall-clock timer at "
                    "1/dt, latest command held, stale commands zeroed, plant and controller "
                    "under SCHED_FIFO 50 (default: lockstep)")
    sp.add_argument("--keep-cpus-awake", action="store_true", help="one SCHED_IDLE spinner "
                    "per CPU for the run, so no core halts (idle=poll from user space): on a "
                    "virtual machine it takes the 1 kHz jitter p99 from ~0.3 to ~0.05 ms; "
                    "costs every core at 100 %%")
    sp.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID for the run "
                    "(default: $ROS_DOMAIN_ID or one derived from the process id)")
    sp.set_defaults(func=cmd_launch)

    sp = sub.add_parser("report", help="metrics and figures from a bag")
    sp.add_argument("bag", help="bag folder (metadata.yaml + .mcap)")
    sp.add_argument("--out", required=True, help="output folder")
    sp.set_defaults(func=cmd_report)

    sp = sub.add_parser("bag", help="bag tools")
    bsub = sp.add_subparsers(dest="bag_cmd", required=True)
    b = bsub.add_parser("repair", help="rebuild index and metadata.yaml of a cut-short bag")
    b.add_argument("bag")
    b = bsub.add_parser("info", help="topics, types and counts of a bag")
    b.add_argument("bag")
    sp.set_defaults(func=cmd_bag)

    sp = sub.add_parser("demo", help="the docking study: control 1 vs control 2 over DDS")
    sp.add_argument("--out", default="demo_out", help="output folder (default demo_out)")
    sp.add_argument("--short", action="store_true", help="short runs (a smoke test)")
    sp.add_argument("--domain-id", type=int, default=None)
    sp.set_defaults(func=cmd_demo)

    sp = sub.add_parser("run", help="run one node of the package")
    sp.add_argument("node")
    sp.add_argument("ros_args", nargs=argparse.REMAINDER)
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("workspace", help="the elbow arm's reachable workspace (figure)")
    sp.add_argument("--out", default="workspace.png", help="PNG file to write")
    sp.add_argument("--params", default=None, help="params file of the elbow model")
    sp.set_defaults(func=lambda a: _delegate("space_docking.planning.cli", "cmd_workspace", a))

    sp = sub.add_parser("sweep", help="elbow tracking error against trajectory frequency")
    sp.add_argument("--out", default="sweep_out", help="output folder (CSV and figure)")
    sp.add_argument("--quick", action="store_true", help="a few points, short runs")
    sp.set_defaults(func=lambda a: _delegate("space_docking.analysis.sweep", "cmd_sweep", a))

    sp = sub.add_parser("bench", help="benchmarks side by side (transport, loop, laws, ...)")
    sp.add_argument("--out", default="bench.json", help="JSON file to write")
    sp.add_argument("--profile-loop", action="store_true", help="instead: run the lockstep "
                    "docking loop with CPU timers around each node's hot functions and print "
                    "where the time goes (space_docking.loopprofile)")
    sp.add_argument("--quick", action="store_true", help="short measurements")
    sp.set_defaults(func=lambda a: _delegate("space_docking.bench", "cmd_bench", a))

    sp = sub.add_parser("params", help="the parameters of a node (Markdown table)")
    sp.add_argument("node", nargs="?", help="plant_simulator, ik_trajectory or a controller")
    sp.add_argument("--model", default="space_robot", help="plant model (model.name)")
    sp.add_argument("--markdown", action="store_true", help="instead: every node and model, "
                    "the page docs/parameters.md")
    sp.add_argument("--out", default=None, help="with --markdown: write the page to this file "
                    "(default: print it)")
    sp.set_defaults(func=cmd_params)

    sp = sub.add_parser("lifecycle", help="show or change a running controller's lifecycle "
                        "state (configure, activate, deactivate, cleanup, shutdown)")
    sp.add_argument("node", help="fully qualified node name, e.g. /space_robot/apm_control2")
    sp.add_argument("transition", nargs="?", default=None,
                    choices=("configure", "activate", "deactivate", "cleanup", "shutdown"))
    sp.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID of the run")
    sp.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the node")
    sp.set_defaults(func=lambda a: _delegate("space_docking.nodes.lifecycle_support",
                                             "cmd_lifecycle", a))

    sp = sub.add_parser("launch-file", help="write a ROS 2 Python launch file for a scenario "
                        "(the nodes, namespace and parameters `launch` uses)")
    sp.add_argument("scenario", help="scenario file or name in config/")
    sp.add_argument("--out", default=None, help="file to write (default SCENARIO.launch.py)")
    sp.set_defaults(func=lambda a: _delegate("space_docking.launch_file", "cmd_launch_file", a))

    sp = sub.add_parser("scenarios", help="list the scenarios in config/")
    sp.set_defaults(func=cmd_scenarios)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("MPLBACKEND", "Agg")
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 2
    except SpaceDockingError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
