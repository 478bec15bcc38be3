"""The ``space-docking`` command: run nodes and scenarios, report on bags, the demo.

    space-docking simulate SCENARIO --out DIR      in process (sim/ loop), no DDS
    space-docking launch SCENARIO --out DIR        nodes as processes over DDS, bag + report
    space-docking report BAG --out DIR             metrics.json and figures from a bag alone
    space-docking bag repair BAG | bag info BAG    rebuild a cut-short bag / list it
    space-docking demo --out DIR                   the docking study, control 1 vs control 2
    space-docking run NODE [ROS ARGS...]           one node (as `ros2 run space_docking NODE`)
    space-docking scenarios                        the scenarios shipped in config/
    space-docking inspect SCENARIO                 start pose, reach, wall, schedule: checks before a run
    space-docking topic list|echo|hz, param list|get|set   ros2-like verbs via rclpy
    space-docking campaign SPEC --out DIR          many runs (grid, Monte Carlo) on Dask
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


def _preflight(args, raw) -> None:
    """Before a docking run: refuse what cannot work (the start behind the wall), warn about
    a target out of reach, a schedule made for another path, a duration too short."""
    from space_docking.catalog import check_overrides
    from space_docking.run import configs
    from space_docking.scenario import load_scenario
    sc = load_scenario(args.scenario)
    if args.controller:
        sc = sc.with_controller(args.controller)
    if sc.controller is None:
        return
    pc, cc = configs(sc, check_overrides(sc, raw, ["bag_recorder"]
                                         if getattr(args, "no_record", True) is False else []))
    if "target.pose" not in cc.values:
        return
    from space_docking.preflight import refuse_or_warn
    refuse_or_warn(pc, cc, lambda line: print(f"warning: {line}", file=sys.stderr, flush=True))


def cmd_inspect(args) -> int:
    """The start's end-effector pose, reach, wall, schedule and the preflight findings."""
    from space_docking.catalog import check_overrides
    from space_docking.preflight import describe, inspect_docking
    from space_docking.run import configs
    from space_docking.scenario import load_scenario
    sc = load_scenario(args.scenario)
    if args.controller:
        sc = sc.with_controller(args.controller)
    from space_docking.sim.config import plant_config
    ov = check_overrides(sc, _overrides(args.set))
    for node, carried in sc.carried.items():  # --controller: the task the old one had
        ov[node] = {**carried, **ov.get(node, {})}
    try:
        pc, cc = configs(sc, ov)
    except ConfigError as err:  # no target yet, say: the start alone is worth seeing
        if "target.pose" in {**sc.node_params(sc.controller), **ov.get(sc.controller, {})}:
            raise  # a target is given and something is wrong: one line, exit 2
        pc = plant_config({**sc.node_params("plant_simulator"),
                           **ov.get("plant_simulator", {})})
        cc, note = None, f"controller {sc.controller}: {err}"
    else:
        note = ""
    ins = inspect_docking(pc, cc if cc is not None and "target.pose" in cc.values else None)
    print(f"{sc.name} ({pc.model.__class__.__name__}, controller {sc.controller})")
    print(describe(ins, pc, cc))
    if args.path is not None:
        from space_docking.preflight import suggest
        print(suggest(ins.start_pose, args.path))
    if note:
        print(f"note: {note}")
    return 2 if ins.errors else 0


def cmd_simulate(args) -> int:
    from space_docking.run import save_trajectory, simulate_scenario, write_json
    out = Path(args.out)

    def progress(t):
        if args.progress:
            print(f"  t = {t:.1f} s", flush=True)

    raw = _overrides(args.set)
    _preflight(args, raw)
    res = simulate_scenario(args.scenario, raw, args.controller, progress=progress)
    write_json(out / "metrics.json", res.metrics)
    save_trajectory(out / "trajectory.npz", res.trajectory)
    from space_docking.analysis.sim_report import _reference, figures_for, recorded_run, \
        run_description, write_run_file
    from space_docking.catalog import check_overrides
    typed = check_overrides(res.scenario, raw)
    write_run_file(out, res, typed)
    figures = [] if args.no_figures else figures_for(
        recorded_run(res, out), _reference(run_description(res, typed), res.plant), out)
    _print_metrics(res.scenario.name, res.metrics)
    print(f"wrote {out / 'metrics.json'}, trajectory.npz, run.json and {len(figures)} figures")
    return 0


def cmd_launch(args) -> int:
    from space_docking.run import launch_scenario, realtime_overrides
    out = Path(args.out)
    overrides = _overrides(args.set)
    _preflight(args, overrides)
    if args.realtime:
        overrides = realtime_overrides(args.scenario, args.controller, overrides)
    from space_docking.progress import Progress, parse_progress
    from space_docking.transport import link_from_args
    link = link_from_args(args.interface, args.peers)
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
                          progress=progress, keep_cpus_awake=args.keep_cpus_awake,
                          only=args.only, link=link, lifecycle_timeout=args.lifecycle_timeout)
    if bar:
        bar[0].close()
    if not res.ok:
        main = "plant_simulator" if "plant_simulator" in res.returncodes else "run_watcher"
        raise SpaceDockingError(
            f"{main} exited with code {res.returncodes.get(main)}: "
            + _log_error(res.logs.get(main)))
    print(f"run over DDS done in {res.wall_time:.1f} s wall; logs in {out / 'logs'}")
    if res.bag is None:
        print("no bag recorded (--no-record): no metrics.json and no figures; the plant's "
              f"run report is at the end of {out / 'logs' / 'plant_simulator.log'}")
        return 0
    from space_docking.analysis.report import report_bag
    rep = report_bag(res.bag, out, draw=not args.no_figures,
                     progress=_report_progress(res.bag))
    _print_metrics(Path(args.scenario).stem, rep.metrics)
    print(f"wrote {out / 'metrics.json'} and {len(rep.figures)} figures")
    return 0


def _log_error(path) -> str:
    from space_docking.run import last_line
    return last_line(path) if path else ""


def _bag_path(path: Path) -> Path:
    """``path`` if it holds a bag (a folder with one .mcap, or an .mcap file), else one line."""
    from space_docking.bag.reader import find_bag_files
    if not path.exists():
        raise ConfigError(f"bag '{path}': no such file or folder")
    try:
        _, mcap = find_bag_files(path)
    except FileNotFoundError as err:
        raise ConfigError(f"bag '{path}': not a bag ({err}); a bag is a folder with "
                          "metadata.yaml and one .mcap file") from None
    with open(mcap, "rb") as fh:
        magic = fh.read(8)
    if magic != b"\x89MCAP0\r\n":
        hint = (": a `simulate` trajectory; report its folder instead"
                if mcap.suffix == ".npz" else "")
        raise ConfigError(f"bag '{path}': '{mcap.name}' is not an MCAP file{hint}")
    return path


LONG_BAG_BYTES = 8 << 20
"""[bytes] of MCAP from which ``report`` shows its progress (stages) on stderr."""


def _report_progress(bag: Path):
    """``progress(done, total, stage)`` for :func:`report_bag` on a long bag, else None."""
    size = sum(p.stat().st_size for p in bag.glob("*.mcap")) if bag.is_dir() else \
        bag.stat().st_size
    if size < LONG_BAG_BYTES:
        return None
    from space_docking.progress import Progress
    bar = Progress(0, "report", "stages", integer=True)

    def progress(done: int, total: int, stage: str) -> None:
        bar.total = float(total)
        bar.update(done, stage)
        if done >= total:
            bar.close()
    return progress


def cmd_report(args) -> int:
    import shutil
    from space_docking.analysis.sim_report import is_sim_folder, report_sim_folder
    src, out = Path(args.bag), Path(args.out)
    sim = is_sim_folder(src)
    if not sim:
        _bag_path(src)
    created = not out.exists()
    try:
        if sim:
            rep = report_sim_folder(src, out)
        else:
            from space_docking.analysis.report import report_bag
            bar = _report_progress(src)
            try:
                rep = report_bag(src, out, progress=bar)
            except (ValueError, KeyError, FileNotFoundError) as err:  # the bag, not the code
                raise ConfigError(f"bag '{src}': cannot be reported ({err})") from None
    except BaseException:
        if created and out.exists():  # nothing half-written: a failed report leaves no folder
            shutil.rmtree(out, ignore_errors=True)
        raise
    _print_metrics(src.name, rep.metrics)
    for note in rep.notes:
        print(f"note: {note}")
    print(f"wrote {Path(args.out) / 'metrics.json'} and {len(rep.figures)} figures")
    return 0


def cmd_bag(args) -> int:
    if args.bag_cmd == "repair":
        from space_docking.bag import repair
        result = repair(_bag_path(Path(args.bag)))
        print(result if isinstance(result, str) else _describe(result))
        return 0
    from space_docking.bag import read_bag
    try:
        bag = read_bag(_bag_path(Path(args.bag)))
    except (ValueError, FileNotFoundError) as err:
        raise ConfigError(f"bag '{args.bag}': cannot be read ({err})") from None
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


def _link_options(args) -> tuple[str | None, str | None, list[str]]:
    """``--interface``/``--peers`` given before the node or after it (before --ros-args)."""
    rest = list(args.ros_args)
    found = {"--interface": args.interface, "--peers": args.peers}
    head = rest[:rest.index("--ros-args")] if "--ros-args" in rest else rest
    tail = rest[len(head):]
    keep = []
    it = iter(head)
    for item in it:
        key, eq, val = item.partition("=")
        if key in found:
            val = val if eq else next(it, None)
            if val is None:
                raise ConfigError(f"{key}: expected an address after it")
            found[key] = val
        else:
            keep.append(item)
    return found["--interface"], found["--peers"], keep + tail


def cmd_run(args) -> int:
    from space_docking import transport
    from space_docking.catalog import NODE_NAMES, unknown_node
    from space_docking.run import executable, launch_link
    if args.node not in NODE_NAMES:
        raise unknown_node(args.node)
    interface, peers, ros_args = _link_options(args)
    link = launch_link(transport.link_from_args(interface, peers))
    cmd = executable(args.node) + ros_args
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if link is not None and not link.loopback:
        transport.apply(os.environ, link)
    os.execv(cmd[0], cmd)
    return 0  # not reached


def cmd_params(args) -> int:
    """The parameters of a node: name, type, default, unit and range, from the specs."""
    if getattr(args, "markdown", False):
        return _params_markdown(args)
    if args.node is None:
        raise ConfigError("params: expected a NODE (`space-docking run --help` lists them) or "
                          "--markdown")
    from space_docking.catalog import node_specs
    specs = node_specs(args.node, args.model)
    from space_docking.params import REQUIRED
    print("| parameter | type | default | description |\n|---|---|---|---|")
    for sp in specs:
        default = "(required)" if sp.default is REQUIRED else repr(sp.default)
        print(f"| `{sp.name}` | {sp.type} | {default} | {sp.doc()} |")
    return 0


def cmd_topic(args) -> int:
    """`topic list|echo|hz` through rclpy (no ROS install needed)."""
    from space_docking import rostools
    if args.topic_cmd == "list":
        rostools.topic_list(args.domain_id, wait=args.wait, types=args.show_types)
    elif args.topic_cmd == "echo":
        rostools.topic_echo(args.topic, args.domain_id, count=args.count, timeout=args.timeout)
    else:
        rostools.topic_hz(args.topic, args.domain_id, duration=args.duration)
    return 0


def cmd_param(args) -> int:
    """`param list|get|set` through rclpy's parameter services."""
    from space_docking import rostools
    if args.param_cmd == "list":
        rostools.param_list(args.node, args.domain_id, wait=args.wait)
    elif args.param_cmd == "get":
        rostools.param_get(args.node, args.name, args.domain_id, wait=args.wait)
    else:
        rostools.param_set(args.node, args.name, args.value, args.domain_id, wait=args.wait)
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


def cmd_native(args) -> int:
    """Build the compiled RK4 step of the URDF plants, or say whether it is used."""
    from space_docking.models import native
    if args.action == "build":
        try:
            out = native.build(force=args.force,
                               echo=(lambda c: print(c, file=sys.stderr)) if args.verbose
                               else None)
        except native.NativeBuildError as err:
            raise SpaceDockingError(f"native build: {err} (the Python step is used)") from None
        print(f"native step: built {out}")
        return 0
    st = native.status()
    print(f"native step: {'used' if st['used'] else 'not used: ' + st['why']} ({st['path']})")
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
    def plain(text: str) -> str:  # the docstring's reStructuredText ``literals``, unquoted
        return text.replace("``", "")

    p = argparse.ArgumentParser(prog=PROG, description=plain(__doc__.split("\n\n")[0]),
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=plain(__doc__.split("\n\n", 1)[1]))
    sub = p.add_subparsers(dest="cmd", required=True, metavar="COMMAND")

    def link_args(sp):
        sp.add_argument("--interface", default=None, metavar="ADDR", help="the one local "
                        "IPv4 address DDS may use (default: 127.0.0.1, this machine only)")
        sp.add_argument("--peers", default=None, metavar="ADDR[,ADDR]", help="unicast "
                        "discovery peers on other hosts (needs --interface; no multicast)")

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
    sp.add_argument("--no-figures", action="store_true", help="write metrics.json, "
                    "trajectory.npz and run.json only (no PNG figures)")
    sp.set_defaults(func=cmd_simulate)

    sp = sub.add_parser("launch", help="run a scenario's nodes as processes over DDS")
    scenario_args(sp)
    sp.add_argument("--no-record", action="store_true", help="record no bag")
    sp.add_argument("--no-figures", action="store_true", help="from the bag write "
                    "metrics.json only (no PNG figures, no motion.gif)")
    sp.add_argument("--realtime", action="store_true", help="plant on a wall-clock timer at "
                    "1/dt, latest command held, stale commands zeroed, plant and controller "
                    "under SCHED_FIFO 50 (default: lockstep)")
    sp.add_argument("--keep-cpus-awake", action="store_true", help="one SCHED_IDLE spinner "
                    "per CPU for the run, so no core halts (idle=poll from user space): on a "
                    "virtual machine it takes the 1 kHz jitter p99 from ~0.3 to ~0.05 ms; "
                    "costs every core at 100 %%")
    sp.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID for the run "
                    "(default: $ROS_DOMAIN_ID or one derived from the process id)")
    sp.add_argument("--only", default=None, metavar="NODE[,NODE]", help="start only these "
                    "nodes of the scenario (bag_recorder among them): one host's share of a "
                    "run split across hosts (docs/several-hosts.md)")
    sp.add_argument("--lifecycle-timeout", type=float, default=None, metavar="S",
                    help="wall time launch waits for each lifecycle transition (configure, "
                    "activate) of the controllers it drives (default 30)")
    link_args(sp)
    sp.set_defaults(func=cmd_launch)

    sp = sub.add_parser("report", help="metrics and figures from a bag (or a simulate folder)")
    sp.add_argument("bag", help="bag folder (metadata.yaml + .mcap), or the --out folder of "
                    "`simulate`")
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

    from space_docking.catalog import NODE_ROLES
    sp = sub.add_parser("run", help="run one node of the package",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        epilog="nodes:\n" + "\n".join(f"  {n:34s} {r}"
                                                      for n, r in NODE_ROLES.items())
                        + "\n\nexample: space-docking run plant_simulator --ros-args "
                        "--params-file FILE")
    link_args(sp)
    sp.add_argument("node", help="node executable (listed below)")
    sp.add_argument("ros_args", nargs=argparse.REMAINDER)
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("workspace", help="the elbow arm's reachable workspace (figure); "
                        "the six-joint arm's as a 3-D cloud and sections (--params mta6.yaml)")
    sp.add_argument("--out", default="workspace.png", help="PNG file to write")
    sp.add_argument("--params", default=None, help="params file of the elbow model "
                    "(elbow_2dof.yaml) or of the six-joint arm (mta6.yaml)")
    sp.set_defaults(func=lambda a: _delegate("space_docking.planning.cli", "cmd_workspace", a))

    sp = sub.add_parser("sweep", help="elbow tracking error against trajectory frequency; "
                        "the six-joint arm's against the payload's variation (--scenario)")
    sp.add_argument("--out", default="sweep_out", help="output folder (CSV and figure)")
    sp.add_argument("--quick", action="store_true", help="a few points, short runs")
    sp.add_argument("--scenario", default=None, help="elbow_sine (default: the elbow's "
                    "frequency sweep) or a six-joint arm scenario (mta6_alpha_sweep, "
                    "mta6_beta_sweep: payload amplitude x controller x controller model)")
    sp.set_defaults(func=lambda a: _delegate("space_docking.analysis.sweep", "cmd_sweep", a))

    sp = sub.add_parser("bench", help="benchmarks side by side (transport, loop, laws, ...)")
    sp.add_argument("--out", default="bench.json", help="JSON file to write")
    sp.add_argument("--profile-loop", nargs="?", const="space_robot_control1", default=None,
                    metavar="SCENARIO", help="instead: run the lockstep docking loop of "
                    "SCENARIO (default space_robot_control1; space_robot3d_control2: the free "
                    "flyer) with CPU timers around each node's hot functions and print where "
                    "the time goes (space_docking.loopprofile)")
    sp.add_argument("--quick", action="store_true", help="short measurements")
    sp.add_argument("--only", default=None, metavar="SECTION[,SECTION]",
                    help="run only these sections (e.g. mta6_realtime: the six-joint arm's "
                    "1 kHz FL run beside the bare timer loop, interleaved)")
    sp.set_defaults(func=lambda a: _delegate("space_docking.bench", "cmd_bench", a))

    sp = sub.add_parser("params", help="the parameters of a node (Markdown table)")
    sp.add_argument("node", nargs="?", help="a node of the package (`space-docking run --help` "
                    "lists them)")
    sp.add_argument("--model", default="space_robot", help="plant model (model.name)")
    sp.add_argument("--markdown", action="store_true", help="instead: every node and model, "
                    "the page docs/parameters.md")
    sp.add_argument("--out", default=None, help="with --markdown: write the page to this file "
                    "(default: print it)")
    sp.set_defaults(func=cmd_params)

    sp = sub.add_parser("inspect", help="a scenario before it runs: start pose, reach, wall, "
                        "schedule, warnings")
    sp.add_argument("scenario", help="scenario file or name in config/")
    sp.add_argument("--controller", help="controller to use instead of the scenario's")
    sp.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                    help="override one parameter of one node")
    sp.add_argument("--path", type=float, default=None, metavar="D",
                    help="also print a target D m along the hand's axis from the start, the "
                    "wall through it and control 2's breakpoints for it")
    sp.set_defaults(func=cmd_inspect)

    def domain_arg(parser_):
        parser_.add_argument("--domain-id", type=int, default=None, help="ROS domain of the "
                             "run (a launch prints it; default $ROS_DOMAIN_ID, else 0)")

    sp = sub.add_parser("topic", help="topics of a running launch: list, echo, hz (rclpy; "
                        "no ROS install needed)")
    tsub = sp.add_subparsers(dest="topic_cmd", required=True)
    t = tsub.add_parser("list", help="the topics seen on the domain")
    domain_arg(t)
    t.add_argument("-t", "--show-types", action="store_true", help="with their types")
    t.add_argument("--wait", type=float, default=5.0, help="longest discovery time [s]: the "
                   "list is printed once it has not grown for 1 s (5)")
    t = tsub.add_parser("echo", help="print messages of a topic (YAML)")
    t.add_argument("topic", help="full topic name, e.g. /space_robot/joint_states")
    domain_arg(t)
    t.add_argument("--count", type=int, default=1, help="messages to print (1)")
    t.add_argument("--timeout", type=float, default=10.0, help="give up after [s] (10)")
    t = tsub.add_parser("hz", help="receive rate of a topic")
    t.add_argument("topic")
    domain_arg(t)
    t.add_argument("--duration", type=float, default=3.0, help="measure over [s] (3)")
    sp.set_defaults(func=cmd_topic)

    sp = sub.add_parser("param", help="parameters of a running node: list, get, set (rclpy)")
    psub = sp.add_subparsers(dest="param_cmd", required=True)
    for verb, helptext in (("list", "the node's parameter names"),
                           ("get", "one parameter's value"),
                           ("set", "set one parameter (YAML value; nodes that read their "
                            "parameters at start-up refuse it)")):
        t = psub.add_parser(verb, help=helptext)
        t.add_argument("node", help="fully qualified node name, e.g. /elbow/ik_trajectory")
        if verb != "list":
            t.add_argument("name", help="parameter name (dotted)")
        if verb == "set":
            t.add_argument("value", help="YAML value, e.g. 0.5 or [1.0, 2.0]")
        domain_arg(t)
        t.add_argument("--wait", type=float, default=5.0, help="wait for the node [s] (5)")
    sp.set_defaults(func=cmd_param)

    sp = sub.add_parser("campaign", help="many runs of a scenario (grid and Monte Carlo) on "
                        "Dask: one table, resumable")
    from space_docking.campaign.command import add_arguments as campaign_arguments
    campaign_arguments(sp)
    sp.set_defaults(func=lambda a: _delegate("space_docking.campaign.command", "cmd_campaign",
                                             a))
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

    sp = sub.add_parser("native", help="the URDF plants' compiled RK4 step: build it, or "
                        "say whether it is used (the Python step otherwise)")
    sp.add_argument("action", choices=("build", "status"))
    sp.add_argument("--force", action="store_true", help="build again even if built")
    sp.add_argument("--verbose", action="store_true", help="print the compiler's command")
    sp.set_defaults(func=cmd_native)

    sp = sub.add_parser("scenarios", help="list the scenarios in config/")
    sp.set_defaults(func=cmd_scenarios)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from space_docking import transport
    transport.apply()  # in-process rclpy (bench, demo) and every child inherit it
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
    except KeyboardInterrupt as err:
        print(f"{PROG}: {err if str(err).startswith('stopped by') else 'interrupted'}",
              file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader left (`... | head`): no traceback, as cat does
        # the interpreter flushes stdout at exit and would raise again: point it nowhere
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a command the pipe cut


if __name__ == "__main__":
    sys.exit(main())
