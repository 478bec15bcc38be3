"""Every shell command a user would paste from README.md and docs/*.md is run.

The convention (docs/checking.md says it for page writers):

- A command in a ```sh block (also ```bash, ```shell; ```console with ``$ `` prompts) is
  run by :func:`test_page_commands_run`: in a temporary folder, the venv's ``bin/`` first on
  PATH, with this test's own ``ROS_DOMAIN_ID`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``.
  The blocks of one page run in order in one folder (a later block may use what an earlier
  one wrote; ``cd`` and ``export`` carry over; a domain or discovery range the page sets
  is replaced by the test's). It must exit 0, or N when the line ends with a comment
  ``# exit N: ...``.
- A long command runs shortened by an explicit rule below (:func:`plan`): ``launch`` with
  ``--set plant_simulator.duration=1.0`` (replacing a longer duration the page sets), ``sweep`` with ``--quick``, the long scenarios of
  :data:`SHORTENED_SCENARIOS` with a shorter duration, the IK tables of
  :data:`PLANNED_OVER_THE_RUN` planned over the run's duration, a shipped campaign spec with
  ``--check``; a page with one is marked ``slow``.
  ``bench`` (the full one or ``--quick``) and ``demo`` are run by the tests named in
  :data:`COVERED_ELSEWHERE` (checked to exist); here their options are parsed.
  ``make demo`` and ``make test`` are not run from inside the suite: they are what CI runs.
- A command ending in ``&`` runs in the background (two nodes by hand, a node that
  ``space-docking lifecycle`` talks to): not awaited, no exit status checked; whatever
  the page left running is stopped when its script ends. The page's folder holds a copy
  of ``config/`` (``--params-file config/space_robot.yaml`` as from the source tree). A
  plant started by hand (``space-docking run plant_simulator``, or its console script)
  runs ``LAUNCH_DURATION`` through one more params file.
- A command that needs root, two hosts or a ROS install goes in a ```text block preceded
  by a line ``<!-- not run: REASON -->``; it is not run, but its ``space-docking ...``
  lines are parsed and a ``pip install '.[X]'`` must name an extra of the package
  (:func:`test_not_run_commands_parse`). A command that fails on purpose
  or takes long is no reason: it runs with ``# exit N:`` or shortened.
- A run block with a placeholder (``<this repo>``, ``...``, ``DIR``), a program this test
  does not know, or a ``not run`` marker fails :func:`test_every_block_is_classified`,
  with a message saying what to do.
- ``space-docking ...`` in inline code is parsed by the real argument parser
  (:func:`test_inline_commands_parse`), placeholders allowed; a parsed command's
  ``bench --only`` sections and ``run`` node must exist too.

Catches: a page that shows a command that no longer works (a renamed subcommand, option or
scenario, a changed exit code, a command that now fails); a new page whose commands nobody
runs (pages are found by globbing docs/*.md); a long command added without a shortened
variant; a ``not run`` fence without a reason; a renamed option in a command not run.
"""
from __future__ import annotations

import ast
import contextlib
import io
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from space_docking.catalog import NODE_NAMES
from space_docking.scenario import config_dir

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))

RUN_LANGS = {"sh", "bash", "shell", "console"}
NOT_RUN = re.compile(r"^\s*<!--\s*not run:(.*?)-->\s*$")
FENCE = re.compile(r"^(\s*)```(\S*)\s*$")
HEREDOC = re.compile(r"<<-?\s*'?([A-Za-z_]+)'?\s*$")  # a here-document's start (quoted or not)
EXPECT = re.compile(r"^exits?\s+(\d+)\b")
PLACEHOLDER = re.compile(r"<[^<>\s][^<>]*>|\.\.\.")
PLACEHOLDER_WORDS = {"DIR", "FILE", "NAME", "NODE", "SCENARIO", "BAG", "PARAM", "VALUE",
                     "REASON", "HOST", "ADDRESS"}

# Programs a run block may use besides space-docking (run as written); the nodes' console
# scripts too (`apm_control2 --ros-args ...`), but a plant's run is shortened (below).
PLAIN_PROGRAMS = {"cd", "mkdir", "ls", "cat", "head", "tail", "echo", "export", "cp", "mv",
                  "rm", "test", "diff", "grep", "wc", "python", "python3", "true",
                  "kill"} | set(NODE_NAMES)
# Not run from inside the suite, by design.
NOT_RUN_HERE = {
    "make demo": "what CI runs; its code path runs shortened in test/test_report.py "
                 "(demo --short)",
    "make test": "the suite itself; running it from a test would recurse",
}
# Run by another test of the suite (file, function, strings its source must contain).
COVERED_ELSEWHERE = {
    "bench": ("test/test_bench.py", "test_quick_bench_writes_every_figure",
              ('"bench"', '"--quick"')),
    "demo": ("test/test_report.py", "test_demo_layout_on_a_short_run",
             ('"demo"', '"--short"')),
}
# Scenarios of minutes of sim time: run with this duration [s] unless the command sets one
# or expects a failure (which must happen at its own time).
SHORTENED_SCENARIOS = {
    "truss_control1": 10.0, "truss_control2": 10.0, "truss_control2_paper": 10.0,
    "space_robot6_control2": 10.0, "space_robot6_control2_paper": 10.0,
    "elbow_sine": 1.0, "elbow_step": 1.0, "space_robot_control2": 30.0,
    "space_robot_urdf_control2": 30.0, "mta6_alpha_sweep": 1.0, "mta6_beta_sweep": 1.0,
}
# Scenarios whose trajectory node plans its whole look-up table at start (the six-joint
# arm's IK: about 1.7 ms a sample, 7 s for a 4 s table): the table is planned over the
# run's duration (the command's or the shortened one) unless the command sets its length.
PLANNED_OVER_THE_RUN = {"mta6_alpha_sweep": "ik_trajectory.planning.duration",
                        "mta6_beta_sweep": "ik_trajectory.planning.duration"}
LAUNCH_DURATION = 1.0
# A plant started by hand (`space-docking run plant_simulator --ros-args ...`) runs
# LAUNCH_DURATION: one more params file, loaded last (rcl ranks a params file above -p).
PLANT_SHORT_ENV = "DOCS_TEST_PLANT_SHORT"
PLANT_SHORT_YAML = f"/**/plant_simulator:\n  ros__parameters:\n    duration: {LAUNCH_DURATION}\n"
PAGE_TIMEOUT = 600  # [s] a hang fails the page instead of the suite
PARALLEL_PAGES = 2  # pages run at once (this machine has 2 cores)


@dataclass
class Block:
    page: str
    line: int
    lang: str
    text: str
    not_run: str | None  # the reason, when preceded by <!-- not run: REASON -->


@dataclass
class Command:
    page: str
    line: int
    text: str  # as shown, continuation lines joined, trailing comment removed
    expect: int = 0
    run: str | None = None  # what the test runs (None: not run here)
    note: str = ""
    slow: bool = False
    parse_only: list[str] = field(default_factory=list)  # space-docking argv to parse
    background: bool = False  # `COMMAND &`: started, not awaited; stopped at the page's end


def read_blocks(path: Path) -> list[Block]:
    """The fenced blocks of a Markdown file (``` fences, indented ones in lists too)."""
    lines = path.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, lang, start = m.group(1), m.group(2).lower(), i
        prev = next((lines[j] for j in range(i - 1, -1, -1) if lines[j].strip()), "")
        nr = NOT_RUN.match(prev)
        body = []
        i += 1
        while i < len(lines) and lines[i].strip() != "```":
            body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i])
            i += 1
        out.append(Block(path.name if path.parent == ROOT else f"docs/{path.name}",
                         start + 1, lang, "\n".join(body),
                         nr.group(1).strip() if nr else None))
        i += 1
    return out


def _split_comment(line: str) -> tuple[str, str]:
    """``(command, comment)``: the first ``#`` outside quotes that starts a word."""
    quote = None
    for k, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (k == 0 or line[k - 1].isspace()):
            return line[:k].rstrip(), line[k + 1:].strip()
    return line.rstrip(), ""


def block_commands(block: Block) -> list[tuple[int, str, str]]:
    """``(line, command, comment)`` of a run block; console blocks: the ``$ `` lines."""
    raw = block.text.splitlines()
    if block.lang == "console":
        raw = [ln[2:] if ln.startswith("$ ") else "" for ln in raw]
    out, k = [], 0
    while k < len(raw):
        line, first = raw[k], k
        while line.rstrip().endswith("\\") and k + 1 < len(raw):
            k += 1
            line = line.rstrip()[:-1] + " " + raw[k].strip()
        k += 1
        here = HEREDOC.search(line)
        if here:  # `cat > FILE <<'EOF'` ... `EOF`: one command, the text its input
            body = []
            while k < len(raw) and raw[k].strip() != here.group(1):
                body.append(raw[k])
                k += 1
            k += 1
            out.append((block.line + 1 + first,
                        "\n".join([line.strip()] + body + [here.group(1)]), ""))
            continue
        cmd, comment = _split_comment(line.strip())
        if cmd:
            out.append((block.line + 1 + first, cmd, comment))
    return out


def _simple_commands(text: str) -> list[list[str]]:
    lex = shlex.shlex(text, posix=True, punctuation_chars=";&|")
    lex.whitespace_split = True
    parts, cur = [], []
    for tok in lex:
        if tok in (";", "&&", "||", "|", "&"):
            parts.append(cur)
            cur = []
        else:
            cur.append(tok)
    parts.append(cur)
    return [[t for t in p if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*=", t)] or p
            for p in parts if p]


def _duration_set(argv: list[str], key: str = "plant_simulator.duration") -> bool:
    return any(a.startswith(key + "=") for a in argv)


def _set_value(argv: list[str], key: str) -> str | None:
    """The last ``--set KEY=VALUE`` of a command's argv, or None."""
    values = [b.split("=", 1)[1] for a, b in zip(argv, argv[1:])
              if a == "--set" and b.startswith(key + "=")]
    return values[-1] if values else None


def _launch_shortened(argv: list[str]) -> list[str]:
    """A launch runs ``LAUNCH_DURATION`` of sim time: a longer duration the page sets is
    replaced (what runs is the same code path; the page's later commands read the bag)."""
    out, k = [], 0
    while k < len(argv):
        a = argv[k]
        if a == "--set" and k + 1 < len(argv) and _duration_set([argv[k + 1]]):
            value = float(argv[k + 1].split("=", 1)[1])
            out += ["--set", f"plant_simulator.duration={min(value, LAUNCH_DURATION)}"]
            k += 2
            continue
        out.append(a)
        k += 1
    if not _duration_set(out):
        out += ["--set", f"plant_simulator.duration={LAUNCH_DURATION}"]
    return out


def plan(page: str, line: int, text: str, comment: str) -> Command:
    """How the test runs one command; raises ValueError (the message says what to do)."""
    m = EXPECT.match(comment)
    cmd = Command(page, line, text, expect=int(m.group(1)) if m else 0)
    if re.search(r"(?<!&)&$", text.rstrip()) and "\n" not in text:
        if m:
            raise ValueError(f"{page}:{line}: `{text}`: a command in the background (&) has "
                             "no exit status to check: drop the `# exit N:` comment")
        inner = plan(page, line, text.rstrip()[:-1].rstrip(), comment)
        inner.text, inner.background = text, True
        return inner
    if "\n" in text:  # a here-document: the command is its first line, the rest its input
        head = text.split("\n", 1)[0]
        inner = plan(page, line, head, comment)
        if inner.run != head:
            raise ValueError(f"{page}:{line}: `{head}`: a here-document goes to a plain "
                             "program (cat > FILE <<'EOF'), not to a shortened command")
        inner.text = inner.run = text
        return inner
    where = f"{page}:{line}: `{text}`"
    bad = PLACEHOLDER.search(text)
    words = [w for p in _simple_commands(text) for w in p]
    if bad or PLACEHOLDER_WORDS & set(words):
        raise ValueError(f"{where}: a placeholder ({bad.group(0) if bad else 'DIR/NAME/...'}) "
                         "in a run block; write a real value, or fence it as ```text with "
                         "<!-- not run: REASON --> before it")
    if text.strip() in NOT_RUN_HERE or re.fullmatch(r"make (demo|test)( OUT=\S+)?", text):
        cmd.note = NOT_RUN_HERE["make " + text.split()[1]]
        return cmd
    simple = _simple_commands(text)
    for argv in simple:
        prog = argv[0]
        if prog == "space-docking":
            continue
        if prog not in PLAIN_PROGRAMS:
            raise ValueError(f"{where}: this test cannot classify `{prog}`: fence the block "
                             "as ```text with <!-- not run: REASON --> before it (root, two "
                             "hosts, a ROS install), or teach test/test_docs_commands.py how "
                             "to run it")
    sd = [argv for argv in simple if argv[0] == "space-docking"]
    if len(sd) > 1 or (sd and len(simple) > 1):
        long_ = [a for a in sd if len(a) > 1 and a[1] in ("launch", "bench", "demo", "sweep",
                                                             "simulate")]
        if long_:
            raise ValueError(f"{where}: put a space-docking {long_[0][1]} command on a line "
                             "of its own (so the test can shorten it)")
    if not sd:
        cmd.run = text
        if simple and simple[0][0] == "plant_simulator" and cmd.expect == 0:
            cmd.run, cmd.slow = _plant_shortened(text, simple[0]), True
        return cmd
    argv = list(sd[0])
    sub = argv[1] if len(argv) > 1 else ""
    if sub in COVERED_ELSEWHERE and not (sub == "bench" and "--profile-loop" in argv):
        cmd.parse_only = argv[1:]
        file, func, _ = COVERED_ELSEWHERE[sub]
        cmd.note = f"run by {file}::{func}"
        return cmd
    if sub == "launch":
        cmd.slow = True
        if cmd.expect == 0:  # a failure must happen at its own time
            argv = _launch_shortened(argv)
    elif sub == "sweep" and "--quick" not in argv:
        cmd.slow = True
        argv.append("--quick")
    elif sub == "bench":  # --profile-loop: a lockstep run of its own
        cmd.slow = True
    elif sub == "campaign" and len(argv) > 2 and "--check" not in argv \
            and (config_dir() / "campaigns" / f"{argv[2]}.yaml").is_file():
        # a shipped spec is minutes of cases: validated and probed here, the engine itself
        # runs in test/test_campaign.py
        cmd.slow = True
        argv.append("--check")
    elif sub == "simulate" and len(argv) > 2 and cmd.expect == 0:
        scenario = Path(argv[2]).stem
        if scenario in SHORTENED_SCENARIOS and not _duration_set(argv):
            cmd.slow = True
            argv += ["--set", f"plant_simulator.duration={SHORTENED_SCENARIOS[scenario]}"]
        table = PLANNED_OVER_THE_RUN.get(scenario)
        if table and not _duration_set(argv, table) and _duration_set(argv):
            cmd.slow = True
            argv += ["--set", f"{table}={_set_value(argv, 'plant_simulator.duration')}"]
    cmd.parse_only = argv[1:]
    cmd.run = shlex.join(argv)
    if sub == "run" and _run_node(argv[1:]) == "plant_simulator" and cmd.expect == 0:
        cmd.run, cmd.slow = _plant_shortened(cmd.run, argv), True
    return cmd


def _run_node(argv: list[str]) -> str | None:
    """The node of ``run [--interface A] [--peers P] NODE ...`` (None if it does not parse)."""
    from space_docking.cli import parser
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            return parser().parse_args(argv).node
    except SystemExit:
        return None


def _plant_shortened(run: str, argv: list[str]) -> str:
    """A plant node started by hand runs LAUNCH_DURATION unless its arguments set one."""
    if any(re.match(r"duration:=", a) for a in argv):
        return run
    return run + ("" if "--ros-args" in argv else " --ros-args") + \
        f' --params-file "${PLANT_SHORT_ENV}"'


def page_plan(path: Path) -> tuple[list[Command], list[str]]:
    """The commands of a page and the problems found classifying its blocks."""
    commands, problems = [], []
    for block in read_blocks(path):
        where = f"{block.page}:{block.line}"
        if block.not_run is not None:
            if block.lang in RUN_LANGS:
                problems.append(f"{where}: a `not run` command goes in a ```text block, not "
                                f"```{block.lang}")
            elif not block.not_run:
                problems.append(f"{where}: <!-- not run: REASON --> needs a reason")
            problems += [f"{where}: the reason names {f}, which does not exist"
                         for f in re.findall(r"\btest/\w+\.py\b", block.not_run)
                         if not (ROOT / f).is_file()]
            continue
        if block.lang not in RUN_LANGS:
            continue
        found = block_commands(block)
        if not found:
            problems.append(f"{where}: a ```{block.lang} block with no command this test can "
                            "find (console blocks need `$ ` prompts)")
        for line, text, comment in found:
            try:
                commands.append(plan(block.page, line, text, comment))
            except ValueError as err:
                problems.append(str(err))
    return commands, problems


def _parse_error(argv: list[str]) -> str | None:
    """argparse's complaint about ``space-docking ARGV``, or None; for a command that may be
    only parsed here, what the subcommand checks first too: ``bench --only``'s section
    names, ``run``'s node (a placeholder word passes)."""
    from space_docking.cli import parser
    from space_docking.errors import ConfigError
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            args = parser().parse_args(argv)
    except SystemExit as exc:
        if exc.code:
            return err.getvalue().strip().splitlines()[-1] if err.getvalue() else str(exc)
        return None
    if argv[0] == "run" and args.node not in PLACEHOLDER_WORDS:
        from space_docking.catalog import NODE_NAMES
        if args.node not in NODE_NAMES:
            return f"run {args.node}: no such node"
    if argv[0] == "bench" and args.only is not None:
        from space_docking.bench import parse_only
        try:
            parse_only(args.only)
        except ConfigError as exc:
            return str(exc)
    return None


def not_run_commands(path: Path) -> list[tuple[str, int, list[str]]]:
    """``(page, line, argv)`` of each ``space-docking ...`` line of the page's not-run blocks
    (argv without the program), and of each ``pip install`` (argv from ``pip``)
    (``$ `` prompts, continuation lines, comments and ``VAR=value`` prefixes read as in a run
    block; ``...`` dropped as in inline code): not run, but parsed."""
    out = []
    for block in read_blocks(path):
        if block.not_run is None:
            continue
        text = "\n".join(ln[2:] if ln.startswith("$ ") else ln
                         for ln in block.text.splitlines())
        for line, cmd, _ in block_commands(Block(block.page, block.line, "sh", text, None)):
            try:
                simple = _simple_commands(cmd.split("\n", 1)[0])
            except ValueError:  # not shell (an nft table, a YAML file): nothing to parse
                continue
            out += [(block.page, line, [t for t in argv[1:] if t != "..."])
                    for argv in simple if argv and argv[0] == "space-docking"]
            out += [(block.page, line, ["pip", *argv[1:]]) for argv in simple
                    if argv[:2] == ["pip", "install"]]
    return out


PIP_EXTRAS = re.compile(r"^(?:\.|space_docking)\[([^\]]*)\]$")


def _pip_error(argv: list[str]) -> str | None:
    """``pip install '.[X]'`` (or ``space_docking[X]``): X must be an extra of the package."""
    from importlib.metadata import metadata
    known = set(metadata("space_docking").get_all("Provides-Extra") or ())
    for token in argv[2:]:
        m = PIP_EXTRAS.match(token)
        bad = [x for x in (m.group(1).split(",") if m else ()) if x.strip() not in known]
        if bad:
            return f"no extra {', '.join(bad)} in setup.py (extras: {', '.join(sorted(known))})"
    return None


# ---------------------------------------------------------------------------------- tests
PLANS = {p: page_plan(p) for p in PAGES}
RUN_PAGES = [pytest.param(p, id=p.name, marks=[pytest.mark.slow]
                          if any(c.slow for c in PLANS[p][0]) else [])
             for p in PAGES if any(c.run for c in PLANS[p][0])]


def test_pages_exist():
    names = {p.name for p in PAGES}
    for page in ("README.md", "index.md", "space-robot.md", "elbow.md", "parameters.md",
                 "truss-and-redundant-arm.md", "robustness.md", "performance.md",
                 "nodes-and-topics.md", "checking.md", "known-facts.md", "colcon.md"):
        assert page in names, page
    assert "make demo" in (ROOT / "README.md").read_text()
    assert "make test" in (ROOT / "README.md").read_text()


def test_every_block_is_classified():
    problems = [msg for p in PAGES for msg in PLANS[p][1]]
    assert not problems, "\n".join(problems)


def test_every_command_parses():
    bad = []
    for p in PAGES:
        for c in PLANS[p][0]:
            if c.parse_only:
                err = _parse_error(c.parse_only)
                if err:
                    bad.append(f"{c.page}:{c.line}: `{c.text}`: {err}")
    assert not bad, "\n".join(bad)


def test_covered_elsewhere_tests_exist():
    """The tests that run ``bench --quick`` and ``demo --short`` exist and still do."""
    for sub, (file, func, needles) in COVERED_ELSEWHERE.items():
        source = (ROOT / file).read_text()
        fn = next((n for n in ast.walk(ast.parse(source))
                   if isinstance(n, ast.FunctionDef) and n.name == func), None)
        assert fn is not None, f"{file}::{func} (which runs `space-docking {sub}`) is gone"
        body = ast.get_source_segment(source, fn)
        for needle in needles:
            assert needle in body, f"{file}::{func} no longer passes {needle}"


def test_not_run_commands_parse():
    """Catches a renamed subcommand or option in a command that is shown but not run (two
    hosts, root): each ``space-docking ...`` line of a ``not run`` block
    parses (placeholders count as values), and ``bench --only`` names real sections; a
    ``pip install '.[X]'`` names a real extra."""
    found = [c for p in PAGES for c in not_run_commands(p)]
    assert len(found) >= 5, found  # several-hosts.md (3), campaigns.md (TLS, pip) at least
    bad = [f"{page}:{line}: `{shlex.join(argv) if pip else 'space-docking ' + shlex.join(argv)}`"
           f": {err}" for page, line, argv in found
           if (err := _pip_error(argv) if (pip := argv[0] == "pip") else _parse_error(argv))]
    assert not bad, "\n".join(bad)


INLINE = re.compile(r"(?<!`)`(space-docking [^`]+)`(?!`)")


def test_inline_commands_parse():
    """``space-docking ...`` in inline code names a real subcommand and real options; with
    any argument or option it is a whole command and must parse (placeholders count as
    values); a bare ``space-docking SUB`` is a name and must only exist."""
    bad = []
    for p in PAGES:
        text = p.read_text()
        for m in INLINE.finditer(text):
            span = m.group(1)
            argv = [t for t in span.replace("[", " ").replace("]", " ").split()
                    if t != "..."][1:]
            if not argv:
                continue
            err = _parse_error(argv)
            reference = len(argv) <= 2 and not any(t.startswith("-") for t in argv)
            if err and reference and "arguments are required" in err:
                continue  # `space-docking launch`, `space-docking bag repair`: a name
            if err:
                line = text.count("\n", 0, m.start()) + 1
                bad.append(f"{p.name}:{line}: `{span}`: {err}")
    assert not bad, "\n".join(bad)


# A page may set a domain or the discovery range (a page about several hosts would); the
# test keeps its own domain and loopback whatever the page says.
_DDS_SETTINGS = ((re.compile(r"\bROS_DOMAIN_ID=\S+"), "ROS_DOMAIN_ID=$DOCS_TEST_DOMAIN"),
                 (re.compile(r"\bROS_AUTOMATIC_DISCOVERY_RANGE=\S+"),
                  "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"),
                 (re.compile(r"--domain-id[= ]\S+"), "--domain-id $DOCS_TEST_DOMAIN"))


def _contained(run: str) -> str:
    for pattern, repl in _DDS_SETTINGS:
        run = pattern.sub(repl, run)
    return run


def _script(commands: list[Command]) -> str:
    # what a page left in the background is stopped when the page ends, or fails
    lines = ["trap 'kill $(jobs -p) 2>/dev/null; wait' EXIT"]
    for k, c in enumerate(commands):
        if c.run is None:
            continue
        # stdin from /dev/null, but not for a here-document (a later `<` would replace it)
        stdin = "" if "\n" in c.run else " </dev/null"
        lines.append(f"echo '>>> [{k}] {c.page}:{c.line}'")
        if c.background:
            lines.append(_contained(c.run) + stdin + " &")
            continue
        lines += [_contained(c.run) + stdin,
                  f"rc=$?; if [ $rc -ne {c.expect} ]; then echo \"DOCS_COMMAND_FAILED {k} "
                  f"exit $rc\" >&2; exit 97; fi"]
    return "\n".join(lines) + "\nexit 0\n"


def _run_page(page: Path, work: Path) -> subprocess.CompletedProcess:
    from space_docking.domains import allocate_domain
    with allocate_domain(env={}) as lease:  # a domain no other run on this machine holds
        # the page's folder holds a copy of config/ (a page's `config/space_robot.yaml` is
        # the source tree's, where a user reading it stands)
        shutil.copytree(config_dir(), work / "config")
        short = work.parent / "plant_short.yaml"
        short.write_text(PLANT_SHORT_YAML)
        env = dict(os.environ)
        env.update(ROS_DOMAIN_ID=str(lease.domain_id), DOCS_TEST_DOMAIN=str(lease.domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", MPLBACKEND="Agg",
                   PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '')}",
                   **{PLANT_SHORT_ENV: str(short)})
        # a session of its own: a hang is stopped with everything the page started
        proc = subprocess.Popen(["bash", "-c", _script(PLANS[page][0])], cwd=work, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)
        try:
            out, err = proc.communicate(timeout=PAGE_TIMEOUT)
            return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
            return subprocess.CompletedProcess(proc.args, 98, out or "",
                                               f"timed out after {PAGE_TIMEOUT} s")


@pytest.fixture(scope="module")
def page_runs(request, tmp_path_factory):
    """The selected pages' scripts, PARALLEL_PAGES at a time, each on a domain of its own
    (a lease from space_docking.domains) and in a folder of its own: started when the first page test asks, awaited by each.
    Most commands are one single-threaded process, so two pages at once use both cores;
    no other test runs meanwhile (each page test waits for its own page, in order)."""
    pages = [item.callspec.params["page"] for item in request.session.items
             if getattr(item, "originalname", "") == "test_page_commands_run"]
    pool = ThreadPoolExecutor(max_workers=PARALLEL_PAGES, thread_name_prefix="docs-page")
    futures = {page: pool.submit(_run_page, page, tmp_path_factory.mktemp("docs") / page.stem)
               for page in pages}
    try:
        yield futures
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@pytest.mark.parametrize("page", RUN_PAGES)
def test_page_commands_run(page, page_runs):
    commands, problems = PLANS[page]
    if problems:
        pytest.fail("\n".join(problems))
    proc = page_runs[page].result()
    if proc.returncode != 0:
        m = re.search(r"DOCS_COMMAND_FAILED (\d+) exit (\d+)", proc.stderr)
        if m:
            c = commands[int(m.group(1))]
            shown = c.run if c.run == c.text else f"{c.text}` (run as `{c.run}`)"
            pytest.fail(f"{c.page}:{c.line}: `{shown}` exited {m.group(2)}, expected "
                        f"{c.expect}\n--- stdout\n{proc.stdout[-2000:]}\n--- stderr\n"
                        f"{proc.stderr[-2000:]}")
        pytest.fail(f"{page.name}: the commands failed ({proc.returncode})\n{proc.stderr[-3000:]}")


# ----------------------------------------------------------- the classifier itself can fail
def _plan_text(tmp_path, markdown: str):
    page = tmp_path / "page.md"
    page.write_text(markdown)
    return page_plan(page)


def test_classifier_flags_what_the_convention_forbids(tmp_path):
    """An unknown program, a placeholder, a fenced-as-sh not-run block, a reason-less marker,
    a reason naming a test file that does not exist and a prompt-less console block are each
    reported; text blocks are left alone."""
    md = ("```sh\nros2 topic list\n```\n\n"
          "```sh\nspace-docking simulate SCENARIO --out o\n```\n\n"
          "```sh\ngit clone <this repo>\n```\n\n"
          "<!-- not run: root -->\n```sh\nsudo true\n```\n\n"
          "<!-- not run: -->\n```text\nsudo true\n```\n\n"
          "<!-- not run: root; test/test_nothing_here.py runs it -->\n```text\nsudo true\n```\n\n"
          "```console\nno prompt here\n```\n\n"
          "```text\nros2 topic list\n```\n")
    commands, problems = _plan_text(tmp_path, md)
    assert len(problems) == 7, problems
    assert "cannot classify `ros2`" in problems[0]
    assert "placeholder" in problems[1] and "placeholder" in problems[2]
    assert "goes in a ```text block" in problems[3]
    assert "needs a reason" in problems[4]
    assert "test/test_nothing_here.py, which does not exist" in problems[5]
    assert "console" in problems[6]


def test_not_run_blocks_are_parsed(tmp_path):
    """A not-run block's ``space-docking`` lines are found whatever the prompt, continuation
    or prefix, other programs are left alone, and a wrong option or section is reported."""
    page = tmp_path / "page.md"
    page.write_text("<!-- not run: needs two hosts -->\n```text\n"
                    "$ ROS_DOMAIN_ID=42 space-docking launch x --out DIR \\\n"
                    "    --interface 10.0.0.1 --peers 10.0.0.2   # host A\n"
                    "sudo nft -f peers.nft\n"
                    "space-docking simulate x --out o --no-such-option\n"
                    "space-docking bench --only realtime_mta6 --out b.json\n"
                    "space-docking run plant_simulatr --ros-args -p a:=1\n"
                    "pip install '.[campaign]' && pip install 'space_docking[campain]'\n```\n"
                    "```text\nspace-docking simulate x --no-such-option\n```\n")
    found = not_run_commands(page)
    assert [(line, argv[0]) for _, line, argv in found] == \
        [(3, "launch"), (6, "simulate"), (7, "bench"), (8, "run"), (9, "pip"), (9, "pip")], found
    assert found[0][2][-4:] == ["--interface", "10.0.0.1", "--peers", "10.0.0.2"]
    errors = [_parse_error(argv) for _, _, argv in found[:4]]
    assert errors[0] is None
    assert "--no-such-option" in errors[1]
    assert "--only 'realtime_mta6'" in errors[2]
    assert "plant_simulatr: no such node" in errors[3]
    assert _pip_error(found[4][2]) is None and "no extra campain" in _pip_error(found[5][2])


def test_background_commands_and_plants_started_by_hand(tmp_path):
    """``COMMAND &`` is started and not awaited (an exit to check is refused); a plant
    started by hand (``space-docking run plant_simulator``, its console script) runs
    LAUNCH_DURATION through one more params file unless its arguments set a duration;
    what a page left in the background is stopped when the page ends."""
    md = ("```sh\nspace-docking run apm_control1 --ros-args -p a:=1.0 &\n"
          "space-docking run plant_simulator --ros-args -r __ns:=/x\n"
          "plant_simulator\n"
          "space-docking run plant_simulator --ros-args -p duration:=2.0\n"
          "kill %1\n```\n```sh\ntrue &   # exit 1: nothing\n```\n")
    commands, problems = _plan_text(tmp_path, md)
    assert len(problems) == 1 and "no exit status" in problems[0], problems
    short = f' --params-file "${PLANT_SHORT_ENV}"'
    assert [(c.run, c.background) for c in commands] == [
        ("space-docking run apm_control1 --ros-args -p a:=1.0", True),
        ("space-docking run plant_simulator --ros-args -r __ns:=/x" + short, False),
        ("plant_simulator --ros-args" + short, False),
        ("space-docking run plant_simulator --ros-args -p duration:=2.0", False),
        ("kill %1", False)]
    sleeper = ("python -c \"import os, time; open('pid', 'w').write(str(os.getpid())); "
               "time.sleep(60)\" &\n"
               "python -c \"import os, time; [time.sleep(0.05) for _ in range(200) "
               "if not os.path.exists('pid')]\"\n")
    commands, problems = _plan_text(tmp_path, f"```sh\n{sleeper}```\n")
    assert not problems and commands[0].background, problems
    proc = subprocess.run(["bash", "-c", _script(commands)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=30)
    pid = int((tmp_path / "pid").read_text())
    assert proc.returncode == 0, proc
    assert not Path(f"/proc/{pid}").exists(), "the page's background process outlived it"


def test_here_documents_run_whole(tmp_path):
    """`cat > FILE <<'EOF'` ... `EOF` is one command whose lines are not classified (a YAML
    file's keys are no programs), run with its text as input (docs/your-own-scenario.md)."""
    md = "```sh\ncat > s.yaml <<'EOF'\nscenario:\n  nodes: [a]\nEOF\ncat s.yaml\n```\n"
    commands, problems = _plan_text(tmp_path, md)
    assert not problems, problems
    assert [c.run for c in commands] == ["cat > s.yaml <<'EOF'\nscenario:\n  nodes: [a]\nEOF",
                                         "cat s.yaml"]
    proc = subprocess.run(["bash", "-c", _script(commands)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=30)
    assert proc.returncode == 0 and "  nodes: [a]" in proc.stdout, proc


def test_plan_shortens_long_commands_and_reads_expected_exits(tmp_path):
    md = ("```sh\nspace-docking launch space_robot_control1 --out a\n"
          "space-docking simulate truss_control2 --out b\n"
          "space-docking simulate space_robot_control1_zoh01 --out c   # exit 1: diverges\n"
          "space-docking sweep --out d\nspace-docking bench --out e.json\nmake demo\n"
          "space-docking launch space_robot_control1 \\\n  --out f\n"
          "space-docking launch x --set plant_simulator.duration=10 --out g\n```\n"
          "```console\n$ space-docking scenarios\noutput line\n```\n")
    commands, problems = _plan_text(tmp_path, md)
    assert not problems
    runs = [c.run for c in commands]
    assert runs[0].endswith(f"plant_simulator.duration={LAUNCH_DURATION}") and commands[0].slow
    assert runs[1].endswith("plant_simulator.duration=10.0")
    assert commands[2].expect == 1 and runs[2] == \
        "space-docking simulate space_robot_control1_zoh01 --out c"
    assert runs[3].endswith("--quick")
    assert runs[4] is None and "test_bench" in commands[4].note
    assert runs[5] is None and "CI" in commands[5].note
    assert runs[6].startswith("space-docking launch space_robot_control1 --out f")
    assert runs[7] == "space-docking launch x --set plant_simulator.duration=1.0 --out g"
    assert runs[8] == "space-docking scenarios"
    assert _parse_error(["simulate", "x", "--out", "o", "--no-such-option"])


def test_plan_shortens_planned_tables_and_campaigns(tmp_path):
    """The six-joint arm's IK table is planned over the run (its own duration or the
    shortened one), never when the command sets the table or expects a failure; a shipped
    campaign spec runs as ``--check``, a spec the page wrote runs whole."""
    md = ("```sh\nspace-docking simulate mta6_alpha_sweep --out a\n"
          "space-docking simulate mta6_beta_sweep --set plant_simulator.duration=0.6 --out b\n"
          "space-docking simulate mta6_alpha_sweep --set plant_simulator.duration=8.0 "
          "--set ik_trajectory.planning.duration=8.0 --out c   # exit 1: diverges\n"
          "space-docking simulate mta6_alpha_sweep --set ik_trajectory.planning.duration=2.0 "
          "--out d\n"
          "space-docking campaign truss_ff_start_map --out e --workers 2\n"
          "space-docking campaign mine.yaml --out f\n```\n")
    commands, problems = _plan_text(tmp_path, md)
    assert not problems, problems
    runs = [c.run for c in commands]
    assert runs[0] == ("space-docking simulate mta6_alpha_sweep --out a --set "
                       "plant_simulator.duration=1.0 --set ik_trajectory.planning.duration=1.0")
    assert runs[1].endswith("--out b --set ik_trajectory.planning.duration=0.6")
    assert runs[2].endswith("--out c") and commands[2].expect == 1
    assert runs[3].endswith("--out d --set plant_simulator.duration=1.0")
    assert runs[4].endswith("--workers 2 --check") and runs[5].endswith("--out f")
    assert [c.slow for c in commands] == [True, True, False, True, True, False]


# ------------------------------------------------------------------------------- links
LINK = re.compile(r"\[[^\]]+\]\(([^)\s]+)\)")


def _anchors(path: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces to hyphens."""
    out = set()
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            out.add(re.sub(r"[^\w\- ]", "", title).replace(" ", "-"))
    return out


def test_relative_links_resolve():
    """Catches a page renamed or a heading reworded while another page still links to it."""
    bad = []
    for p in PAGES:
        for m in LINK.finditer(p.read_text()):
            target = m.group(1)
            if re.match(r"^[a-z]+:", target):
                continue  # http(s), mailto: not checked here
            file, _, anchor = target.partition("#")
            dest = (p.parent / file).resolve() if file else p
            if not dest.exists():
                bad.append(f"{p.name}: link to {target}: no such file")
            elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
                bad.append(f"{p.name}: link to {target}: no such heading")
    assert not bad, "\n".join(bad)


def test_pages_cannot_move_the_test_off_its_domain_or_loopback():
    """Catches a page's `export ROS_DOMAIN_ID=...`, `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET` or
    `--domain-id N` taking the test's runs onto another domain or off loopback."""
    run = _contained("export ROS_DOMAIN_ID=7 ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET && "
                     "space-docking launch x --out o --domain-id 7")
    assert run == ("export ROS_DOMAIN_ID=$DOCS_TEST_DOMAIN ROS_AUTOMATIC_DISCOVERY_RANGE="
                   "LOCALHOST && space-docking launch x --out o --domain-id $DOCS_TEST_DOMAIN")
