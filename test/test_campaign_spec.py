"""Campaign specs: the cases a spec gives, its success rule, and the bad-input catalogue.

No Dask needed here except for the unreachable-scheduler line (skipped without it).
"""
from __future__ import annotations

import socket
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from space_docking.campaign.rules import failed, parse_rule
from space_docking.campaign.spec import parse_spec
from space_docking.errors import ConfigError

BASE = """
scenario: space_robot_control2
set:
  plant_simulator.duration: 5.0
"""


def spec(text: str):
    return parse_spec(BASE + textwrap.dedent(text))


def test_grid_is_the_full_product_last_fastest_and_elements_go_into_the_array():
    """Catches a grid that zips instead of crossing, or an element written over the whole
    array (initial_positions[3] must change joint 1 only, the rest as the scenario says)."""
    sp = spec("""
    grid:
      apm_control2.gains.kp: [90.0, 180.0]
      plant_simulator.initial_positions[3]: {linspace: [0.7, 0.9, 3]}
    """)
    assert len(sp.cases) == 6
    got = [(c.parameters["apm_control2.gains.kp"],
            c.parameters["plant_simulator.initial_positions[3]"]) for c in sp.cases]
    assert got == [(90.0, 0.7), (90.0, 0.8), (90.0, 0.9), (180.0, 0.7), (180.0, 0.8),
                   (180.0, 0.9)]
    c = sp.cases[4]
    # space_robot_control2.yaml: [0, 0, 0, pi/4, -pi/2, 0]; element 3 replaced by 0.8
    assert c.overrides["plant_simulator"]["initial_positions"] == \
        [0.0, 0.0, 0.0, 0.8, -1.5707963267948966, 0.0]
    assert c.overrides["plant_simulator"]["duration"] == 5.0
    assert c.overrides["apm_control2"] == {"gains.kp": 180.0}


def test_monte_carlo_draws_are_numpys_for_the_seed_and_the_same_for_every_grid_point():
    """The draws are those of numpy's Generator for the seed, in parameter order (an
    independent recomputation); a relative draw multiplies the scenario's value; the
    same spec gives the same cases, another seed other ones."""
    text = """
    grid:
      apm_control2.gains.kp: [90.0, 180.0]
    monte_carlo:
      seed: 11
      draws: 4
      parameters:
        apm_control2.gains.k1: {uniform: [100.0, 200.0]}
        apm_control2.model.masses[1]: {uniform: [0.8, 1.2], relative: true}
    """
    sp = spec(text)
    assert len(sp.cases) == 8
    rng = np.random.default_rng(11)
    mass0 = sp.scenario.node_params("apm_control2")["model.masses"][1]
    want = []
    for _ in range(4):
        want.append((rng.uniform(100.0, 200.0), mass0 * rng.uniform(0.8, 1.2)))
    for i, c in enumerate(sp.cases):
        k1, m = want[i % 4]
        assert c.parameters["apm_control2.gains.k1"] == k1
        assert c.parameters["apm_control2.model.masses[1]"] == pytest.approx(m, rel=1e-15)
        assert c.overrides["apm_control2"]["model.masses"][1] == \
            c.parameters["apm_control2.model.masses[1]"]
        assert "model.masses" not in c.overrides.get("plant_simulator", {})
    again = spec(text)
    assert [c.parameters for c in again.cases] == [c.parameters for c in sp.cases]
    assert again.hash == sp.hash
    other = spec(text.replace("seed: 11", "seed: 12"))
    assert other.hash != sp.hash
    assert other.cases[0].parameters != sp.cases[0].parameters


def test_truncated_normal_stays_in_bounds_and_keeps_its_centre():
    """Catches bounds ignored (draws outside) or a clip (mass piled on the bounds):
    N(180, 40) truncated to [150, 210] (+-a sigma, a = 0.75) has mean 180 and variance
    sigma^2 (1 - 2 a phi(a) / (2 Phi(a) - 1)) (closed form, computed below)."""
    from math import erf, exp, pi, sqrt
    sp = spec("""
    monte_carlo:
      seed: 5
      draws: 4000
      parameters:
        apm_control2.gains.k1: {normal: [180.0, 40.0], bounds: [150.0, 210.0]}
    """)
    x = np.array([c.parameters["apm_control2.gains.k1"] for c in sp.cases])
    assert x.min() >= 150.0 and x.max() <= 210.0
    assert np.sum(x == 150.0) + np.sum(x == 210.0) == 0
    a = 0.75
    phi = exp(-a * a / 2) / sqrt(2 * pi)
    big_phi = 0.5 * (1 + erf(a / sqrt(2)))
    sd = 40.0 * sqrt(1 - 2 * a * phi / (2 * big_phi - 1))
    assert abs(x.mean() - 180.0) < 4 * sd / sqrt(x.size)
    assert x.std() == pytest.approx(sd, rel=0.05)


def test_integers_for_doubles_are_typed_as_set_types_them():
    """``--set apm_control2.gains.kp=90`` means 90.0 (catalog.command_line_value); a grid
    value 90 is the same double, in the case's overrides and in its hash."""
    a = spec("grid:\n  apm_control2.gains.kp: [90, 180]\n")
    b = spec("grid:\n  apm_control2.gains.kp: [90.0, 180.0]\n")
    assert [type(c.overrides["apm_control2"]["gains.kp"]) for c in a.cases] == [float, float]
    assert a.hash == b.hash


def test_controller_axis_and_law_parameters():
    """A grid over controllers: each case runs its law; parameters of another law are
    left out of its overrides (that node is not in the case), kept in its table row."""
    sp = parse_spec(textwrap.dedent("""
    scenario: space_robot_control2
    grid:
      controller: [apm_control1, apm_control2]
      apm_control1.gains.kd[2]: [150.0]
    """))
    assert [c.controller for c in sp.cases] == ["apm_control1", "apm_control2"]
    # the element replaced in the spec's default (200, 200, 200) of apm_control1
    assert sp.cases[0].overrides["apm_control1"]["gains.kd"] == [200.0, 200.0, 150.0]
    # and not handed to the case that runs apm_control2 (no such node there)
    assert "apm_control1" not in sp.cases[1].overrides
    assert sp.cases[1].parameters["apm_control1.gains.kd[2]"] == 150.0


@pytest.mark.parametrize("rule,metrics,ok", [
    ({"docking_time": "set"}, {"docking_time": 3.0}, True),
    ({"docking_time": "set"}, {"docking_time": None}, False),
    ({"docking_time": "unset"}, {}, True),
    ({"min_signed_distance": "> -1e-4"}, {"min_signed_distance": -5e-5}, True),
    ({"min_signed_distance": "> -1e-4"}, {"min_signed_distance": -2e-4}, False),
    ({"min_signed_distance": "> -1e-4"}, {"min_signed_distance": None}, False),
    ({"precontact": False}, {"precontact": False}, True),
    ({"precontact": False}, {"precontact": 0}, False),
    ({"peak_effort[1]": "<= 2"}, {"peak_effort": [5.0, 2.0]}, True),
    ({"peak_effort[2]": "<= 2"}, {"peak_effort": [5.0, 2.0]}, False),
    ({"x": ["> 0", "< 1"]}, {"x": 1.0}, False),
    ({"max_error_deg": "< 1"}, {"max_error_deg": [0.5, 0.9]}, True),
    ({"max_error_deg": "< 1"}, {"max_error_deg": [0.5, 1.5]}, False),
    ({"max_error_deg": "< 1"}, {"max_error_deg": []}, False),
    ({"x": 2.5}, {"x": 2.5}, True),
])
def test_success_rule(rule, metrics, ok):
    """Each condition kind, by hand: catches a comparison on an unset metric counted as
    true, a bool taken for a number, an index past the end not failing."""
    assert (not failed(parse_rule(rule), metrics)) is ok


BAD = [
    # (spec text after BASE, a fragment the one line must contain)
    ("grid:\n  apm_contrl2.gains.kp: [1.0]\n", "node 'apm_contrl2' is not a node"),
    ("grid:\n  apm_control2.gains.kq: [1.0]\n", "'gains.kq' is not a parameter of apm_control2"),
    ("grid:\n  apm_control2.gains.kp: [fast, 180.0]\n", "'gains.kp' = 'fast': expected a double"),
    ("grid:\n  apm_control2.schedule.breakpoints: [0.5]\n", "expected a list of doubles"),
    ("grid:\n  apm_control2.gains.kp: []\n", "the list of values is empty"),
    ("grid: {}\n", "grid is empty"),
    ("grid:\n", "grid is empty"),
    ("grid:\n  plant_simulator.dt: [-0.01]\n", "parameter 'dt' = -0.01: expected > 0"),
    ("monte_carlo:\n  seed: 1\n  draws: 3\n  parameters:\n"
     "    plant_simulator.dt: {normal: [0.01, 0.002]}\n", "needs bounds"),
    ("monte_carlo:\n  seed: 1\n  draws: 3\n  parameters:\n"
     "    plant_simulator.dt: {uniform: [-0.01, 0.02]}\n", "outside the range"),
    ("monte_carlo:\n  seed: 1\n  draws: 0\n  parameters:\n"
     "    apm_control2.gains.kp: {uniform: [1.0, 2.0]}\n", "draws = 0"),
    ("grid:\n  plant_simulator.initial_positions[6]: [0.1]\n", "index 6 is out of range"),
    ("grid:\n  plant_simulator.duration[0]: [0.1]\n", "not an array"),
    ("grid:\n  apm_control2.gains.kp: [1.0]\nsucess: {docking_time: set}\n",
     "unknown key 'sucess'"),
    ("grid:\n  apm_control2.gains.kp: [1.0]\nsuccess: {docking_time: '~ 3'}\n",
     "expected set, unset"),
    ("grid:\n  plant_simulator.mode: {values: [lockstep], relative: true}\n",
     "relative values need a double"),
    ("grid:\n  controller: [apm_control9]\n", "'apm_control9' is not a controller"),
    ("set:\n  plant_simulator.dt: true\ngrid:\n  apm_control2.gains.kp: [1.0]\n",
     "'dt' = True: expected a double"),
]


@pytest.mark.parametrize("text,fragment", BAD, ids=[b[1][:30] for b in BAD])
def test_bad_spec_is_one_line_naming_the_problem(text, fragment):
    """Each bad input is refused when the spec is read, before anything runs, with one
    line that names the parameter (a typo must never run a campaign of defaults)."""
    full = ("scenario: space_robot_control2\n" if text.startswith("set:") else BASE) + text
    with pytest.raises(ConfigError) as info:
        parse_spec(full)
    msg = str(info.value)
    assert fragment in msg, msg
    assert "\n" not in msg


def _cli(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "space_docking.cli", *args],
                          capture_output=True, text=True, timeout=timeout)


def test_cli_bad_metric_and_exit_2(tmp_path):
    """A metric the runs do not give is refused before any case runs (checked against a
    two-step run of the scenario): exit 2, one line, nothing written."""
    f = tmp_path / "c.yaml"
    f.write_text(BASE + "grid:\n  apm_control2.gains.kp: [90.0]\nmetrics: [docking_tme]\n")
    r = _cli("campaign", str(f), "--out", str(tmp_path / "out"))
    assert r.returncode == 2, r.stderr
    assert "metric 'docking_tme' is not one the runs give" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_cli_unreachable_scheduler(tmp_path):
    """An address nobody listens on: exit 2 within the connect timeout, nothing run."""
    pytest.importorskip("distributed")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    f = tmp_path / "c.yaml"
    f.write_text(BASE + "grid:\n  apm_control2.gains.kp: [90.0]\n")
    r = _cli("campaign", str(f), "--out", str(tmp_path / "out"), "--scheduler",
             f"tcp://127.0.0.1:{port}", "--connect-timeout", "1")
    assert r.returncode == 2, r.stderr
    assert f"--scheduler tcp://127.0.0.1:{port}: unreachable" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "cases").exists()


def test_without_dask_the_command_says_how_to_get_it(tmp_path, capsys, monkeypatch):
    """With distributed not importable: exit 1 and the pip line, no traceback."""
    from space_docking import cli
    monkeypatch.setitem(sys.modules, "distributed", None)
    f = tmp_path / "c.yaml"
    f.write_text(BASE + "grid:\n  apm_control2.gains.kp: [90.0]\n")
    assert cli.main(["campaign", str(f), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "pip install 'space_docking[campaign]'" in err


def test_figures_worst_metric_and_map(tmp_path):
    """On a hand-made table: the worst value per parameter is the lowest for a '>' rule
    (a max here would put 0.3 in the panel, not -0.2), list metrics count by their worst
    element, and the two-parameter map is drawn with the stopped case marked."""
    from space_docking.campaign.figures import (_metric, campaign_figures, focus_metric,
                                                per_parameter)
    sp = spec("""
    grid:
      apm_control2.gains.kp: [90.0, 180.0]
      apm_control2.gains.k1: [100.0, 200.0]
    success: {min_signed_distance: "> -1e-4"}
    """)
    rows = []
    for c, d in zip(sp.cases, (0.3, -0.2, None, 0.1)):
        rows.append({**c.parameters, "case": c.index, "min_signed_distance": d,
                     "outcome": "error" if d is None else
                     ("success" if d > -1e-4 else "failure")})
    metric, worst, threshold = focus_metric(sp, rows)
    assert (metric, worst, threshold) == ("min_signed_distance", "min", -1e-4)
    # kp = 90: cases 0, 1 (0.3, -0.2) -> lowest -0.2, success 1/2; kp = 180: cases 2, 3
    # (stopped, 0.1) -> lowest 0.1, success 1/2 (the stopped case counts as unsuccessful)
    centres, rate, wv = per_parameter(rows, "apm_control2.gains.kp", metric, worst)
    assert list(centres) == [90.0, 180.0]
    assert list(rate) == [0.5, 0.5] and list(wv) == [-0.2, 0.1]
    assert _metric({"e": [0.5, 2.0, 1.0]}, "e", "max") == 2.0
    assert _metric({"e": [0.5, 2.0, 1.0]}, "e", "min") == 0.5
    figs = campaign_figures(rows, sp, tmp_path)
    names = sorted(p.name for p in figs)
    assert names == ["map.png", "success_apm_control2.gains.k1.png",
                     "success_apm_control2.gains.kp.png"]
    assert all(p.stat().st_size > 5000 for p in figs)
