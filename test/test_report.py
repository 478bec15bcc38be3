"""Launch over DDS (processes), record, report from the bag alone; the demo's layout."""
import json

import numpy as np
import pytest

from space_docking.analysis.from_bag import load_run
from space_docking.analysis.report import report_bag
from space_docking.run import launch_scenario, simulate_scenario

DURATION = 120.0  # the demo's control 2 run: 12,000 steps, long enough for a lagging
# recorder to lose samples if a writer's history were too short
FIGURES = {"distance.png", "speed_vs_distance.png", "motion.png", "path.png", "efforts.png",
           "lyapunov.png", "joints.png"}


def _close(a, b, path=""):
    """Metrics dicts equal: numbers to 1e-9 relative, the rest exactly."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12), path
    else:
        assert a == b, path


@pytest.fixture(scope="module")
def launched(tmp_path_factory):
    import os
    out = tmp_path_factory.mktemp("launch")
    domain = 120 + (os.getpid() * 7 + 99) % 100
    res = launch_scenario("space_robot_control2", out,
                          {"plant_simulator": {"duration": DURATION}}, domain_id=domain,
                          timeout=120)
    return res


@pytest.fixture(scope="module")
def launched_report(launched, tmp_path_factory):
    """The full report (figures, GIF) of the launched run's bag, drawn once."""
    return report_bag(launched.bag, tmp_path_factory.mktemp("report"))


def test_launch_records_every_state(launched):
    import re
    from space_docking.bag import read_bag
    assert launched.ok, launched.returncodes
    # the bag holds every message the plant published (its own count, duplicates included)
    log = launched.logs["plant_simulator"].read_text()
    published = int(re.search(r"(\d+) states published", log).group(1))
    bag = read_bag(launched.bag)
    for topic in ("joint_states", "end_effector/pose", "end_effector/twist", "base/odom"):
        assert bag.topics[f"/space_robot/{topic}"].message_count == published, topic
    assert bag.topics["/clock"].message_count == published
    # and every command and internals message: one per state but the last (>=: answers to
    # re-published states)
    steps = int(round(DURATION / 0.01))
    for topic in ("effort_command", "apm_control2/internals"):
        assert bag.topics[f"/space_robot/{topic}"].message_count >= steps, topic
    run = load_run(launched.bag)
    assert run.trajectory.t.size == steps + 1
    assert run.trajectory.complete
    assert not np.isnan(run.trajectory.tau).any()
    assert run.metadata["controller"] == "apm_control2"


def test_report_from_bag_matches_in_process(launched_report):
    rep = launched_report
    names = {p.name for p in rep.figures}
    assert FIGURES <= names
    for p in rep.figures:
        assert p.stat().st_size > 10_000, p  # a drawn figure, not an empty canvas
    ref = simulate_scenario("space_robot_control2", {"plant_simulator": {"duration": DURATION}})
    got = json.loads((rep.out / "metrics.json").read_text())
    expected = json.loads(json.dumps(ref.metrics))
    common = {k: got[k] for k in expected}
    _close(common, expected)


def test_report_says_when_a_bag_is_cut_short(launched, tmp_path):
    import shutil
    from space_docking.bag import BagWriter, read_bag
    bag = read_bag(launched.bag)
    # a bag with the first half of the states only: as if the run had stopped
    cut = tmp_path / "cut"
    with BagWriter(cut, metadata=dict(bag.metadata)) as w:
        for name, info in bag.topics.items():
            w.add_topic(name, info.type, info.offered_qos_profiles)
        for name in bag.topics:
            items = bag.raw_messages(name)
            for t, data in items[: len(items) // 2]:
                w.write(name, data, t)
    rep = report_bag(cut, tmp_path / "rep")
    assert rep.metrics["complete"] is False
    assert any("cut short" in n for n in rep.notes)
    assert rep.metrics["sim_time"] < DURATION
    shutil.rmtree(cut)


def test_demo_layout_on_a_short_run(tmp_path, ros_domain, capsys):
    from space_docking.cli import main
    assert main(["demo", "--out", str(tmp_path), "--short", "--domain-id",
                 str(ros_domain)]) == 0
    printed = capsys.readouterr().out
    assert "precontact" in printed and str(tmp_path) in printed
    assert "sim t = 5.0 / 5.0 s" in printed  # progress shown for each run
    for scen in ("space_robot_control1", "space_robot_control2"):
        d = tmp_path / scen
        assert (d / "bag" / "metadata.yaml").is_file()
        assert (d / "metrics.json").is_file()
        assert FIGURES <= {p.name for p in d.glob("*.png")}
    assert (tmp_path / "comparison.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary) == {"control 1", "control 2"}


def test_report_without_figures_has_the_same_metrics(launched, launched_report, tmp_path):
    """``launch --no-figures`` (a campaign's DDS case): the same metrics.json as the full
    report, and no figure or GIF written. Catches a metric computed only while drawing."""
    full = launched_report
    bare = report_bag(launched.bag, tmp_path / "bare", draw=False)
    assert bare.figures == [] and not list((tmp_path / "bare").glob("*.png")) and \
        not (tmp_path / "bare" / "motion.gif").exists()
    a = json.loads((full.out / "metrics.json").read_text())
    b = json.loads((tmp_path / "bare" / "metrics.json").read_text())
    a.pop("bag"), b.pop("bag")
    assert a == b and full.figures


def test_simulate_draws_the_figures_of_a_launch_report(launched_report, tmp_path):
    """Issue 13: `simulate` writes the same figures a launch's report draws from its bag
    (catches a figure added to report_bag but not to the simulate path). Not motion.gif:
    it is drawn from the markers the bag recorded (one source with what Foxglove shows),
    and a simulate run has no bag."""
    from space_docking.cli import main
    rep = launched_report
    assert main(["simulate", "space_robot_control2", "--out", str(tmp_path / "sim"),
                 "--set", "plant_simulator.duration=2.0"]) == 0
    assert {p.name for p in (tmp_path / "sim").glob("*.png")} == \
        {p.name for p in rep.figures if p.suffix == ".png"}
