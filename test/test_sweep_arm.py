"""The six-joint arm's sweep (``space-docking sweep --scenario mta6_...``): a cell is the
``simulate`` run its row names, bit for bit; the scale reaches the plant and the controller."""
import csv
import json
import math
import shlex

import numpy as np
import pytest

from space_docking.analysis import sweep_arm
from space_docking.cli import main
from space_docking.errors import ConfigError

SCENARIO = "mta6_beta_sweep"
# two cells of 0.6 s (error window from 0.5 s): SMC with the nominal model (its K is sized
# from the controller's payload range) and FL with the matched one (the controller's model
# carries the scaled payload), both at half Table 9's amplitudes
TINY = dict(scales=(0.5,), controllers=("sliding_mode_controller",
                                        "feedback_linearization_controller"),
            models=("nominal", "matched"), duration=0.6)


def _same(a, b, where=""):
    """Equal as JSON values (floats bit for bit; NaN equal to NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), where
        for k in a:
            _same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    cases = sweep_arm.arm_cases(SCENARIO, **TINY)
    keep = [c for c in cases if (c.controller, c.model) in
            (("sliding_mode_controller", "nominal"),
             ("feedback_linearization_controller", "matched"))]
    assert len(cases) == 4 and len(keep) == 2
    res = sweep_arm.run_arm_sweep(SCENARIO, **TINY)
    out = tmp_path_factory.mktemp("arm_sweep")
    return res, sweep_arm.write_outputs(res, out), keep


def test_a_cell_is_the_simulate_run_its_row_names(tiny, tmp_path):
    """Two cells of the sweep against ``space-docking simulate`` run alone with the command
    each CSV row carries: every metric equal bit for bit (JSON floats round-trip exactly).
    Catches a sweep that runs its cases differently from ``simulate`` (another plan, the
    scale given to the plant only, the SMC sized from Table 9's range instead of the
    scaled one) or a row whose command does not reproduce it."""
    res, files, keep = tiny
    rows = {(r["controller"], r["model"]): r for r in csv.DictReader(open(files["csv"]))}
    cases = {(c["controller"], c["model"]): c for c in
             json.loads(files["json"].read_text())["cases"]}
    for c in keep:
        key = (c.controller, c.model)
        cmd = shlex.split(rows[key]["command"])
        assert cmd[:3] == ["space-docking", "simulate", SCENARIO]
        out = tmp_path / c.controller
        assert main(cmd[1:] + ["--no-figures", "--out", str(out)]) == 0
        alone = json.loads((out / "metrics.json").read_text())
        _same(cases[key]["metrics"], alone, c.controller)
        assert rows[key]["diverged"] == "False" and rows[key]["error"] == ""


def test_the_scale_reaches_the_plant_and_the_controller_model(tiny):
    """At scale 0.5 the plant's and the controller's payload amplitudes are half Table 9's
    (2.268 kg, 0.019 m, 0.1247 kg m^2, 5 deg) and the constant parts are unchanged; the
    matched FL follows better than the nominal one and with the same plan. Catches a scale
    applied to one amplitude only or to the constant part."""
    from space_docking.scenario import load_scenario
    from space_docking.sim.config import configs

    res, _, _ = tiny
    half = {"mass": 1.134, "com": 0.0095, "inertia": 0.06235,
            "offset_angle": math.radians(2.5)}  # [kg, m, kg m^2, rad]
    for c in res.cases:
        pc, cc = configs(load_scenario(SCENARIO).with_controller(c.controller), c.overrides)
        for name, model in (("plant", pc.model), ("controller", cc.model)):
            p = getattr(model, "payload_range", None) or model.payload
            for k, v in half.items():
                assert getattr(p, f"{k}_amplitude") == pytest.approx(v, abs=1e-12), (name, k)
        assert pc.model.payload.mass == 2.355
    e = res.grid("rms_error_norm_deg")
    c = res.controllers.index("feedback_linearization_controller")
    assert np.all(np.isfinite(e))
    assert e[0, c, res.models.index("matched")] < 0.1 * e[0, c, res.models.index("nominal")]
    assert tiny[1]["figure"].read_bytes()[:4] == b"\x89PNG"


def test_bad_sweep_input_is_one_line(capsys):
    """A scenario that is neither the elbow's nor the arm's, a negative scale, a payload
    scale that makes the mass negative: one line, exit 2 (or ConfigError in process)."""
    assert main(["sweep", "--scenario", "space_robot_control1", "--out", "/tmp/unused"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sweep --scenario 'space_robot_control1'" in err[0]
    with pytest.raises(ConfigError, match="sweep payload scale -1.0: expected a finite"):
        sweep_arm.arm_cases(SCENARIO, scales=(-1.0,))
    with pytest.raises(ConfigError, match="model.payload.mass_amplitude"):
        sweep_arm.run_arm_case(sweep_arm.arm_cases(SCENARIO, scales=(1.5,),
                                                   controllers=("pd",), models=("nominal",),
                                                   duration=0.01)[0])


def test_sweep_command_on_the_arm(tmp_path, monkeypatch, capsys):
    """``space-docking sweep --scenario mta6_alpha_sweep --quick`` goes the arm's way (not
    the elbow's frequency sweep): its table has the payload scale and the simulate command.
    One case of 0.55 s here."""
    monkeypatch.setattr(sweep_arm, "QUICK", dict(scales=(1.0,), models=("nominal",),
                                                 duration=0.55))
    monkeypatch.setattr(sweep_arm, "CONTROLLERS", ("feedback_linearization_controller",))
    assert main(["sweep", "--scenario", "mta6_alpha_sweep", "--quick", "--out",
                 str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(tmp_path / "sweep.csv")))
    assert len(rows) == 1 and rows[0]["payload_scale"] == "1"
    assert rows[0]["command"].startswith("space-docking simulate mta6_alpha_sweep ")
    assert (tmp_path / "sweep.png").is_file()
    cap = capsys.readouterr()
    assert "1 case of mta6_alpha_sweep" in cap.out
    # not a terminal: the progress as plain lines on stderr, the last one 'done'
    assert "sweep: 100 % (1 / 1 cases)" in cap.err and cap.err.rstrip().endswith("sweep: done")
