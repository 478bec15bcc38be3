"""``space-docking bench``: the JSON it writes (a smoke test of ``--quick``) and the parsers
that read the plant's log.

Nothing here asserts a speed: on a shared machine a timed test fails for the wrong
reasons (DESIGN.md, "Tests": speed is measured by benchmarks, not timed tests).
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from space_docking import bench

SECTIONS = ("transport", "transport_raw", "lockstep", "lockstep_recorded", "lockstep_js_only",
            "lockstep3d", "transport_3d", "inprocess", "ode", "realtime", "realtime_awake",
            "mta6_realtime", "recorder", "sweep", "campaign")
MACHINE_KEYS = ("nproc", "cpu_model", "load_average", "load_average_after", "python", "numpy")


# ---------------------------------------------------------------- log parsers (fast)
# Two progress lines 2.5 s of wall time apart, 10 s of sim time at dt = 0.01 s apart:
# 1000 steps / 2.5 s = 400 steps/s; the run complete line reports 380.
PLANT_LOG = """\
[INFO] [1700000000.000000000] [space_robot.plant_simulator]: started (lockstep)
[INFO] [1700000001.000000000] [space_robot.plant_simulator]: progress: t = 3.0 / 60.0 s
[INFO] [1700000003.500000000] [space_robot.plant_simulator]: progress: t = 13.0 / 60.0 s
[INFO] [1700000004.000000000] [space_robot.plant_simulator]: run complete: t = 60 s, \
6000 steps, 6001 states published; 380 steps/s wall
"""

# The plant's real-time summary (one log line): 9990 periods and 10 missed -> 10 / 10000.
REALTIME_LINE = (
    "[INFO] [1700000010.0] [space_robot.plant_simulator]: realtime: 9990 periods, 10 missed "
    "(0.10 %), 3 overruns, 1 work overruns; period jitter p50 0.050 ms, p99 0.400 ms, max "
    "1.200 ms; work p50 0.300 ms, p99 0.800 ms; real-time factor 0.990; command lag [steps] "
    "0: 9000, 1: 990; zero effort 1 periods before the first command, 0 stale (0 times)")


def test_plant_log_rates_reads_both_figures():
    rates = bench.plant_log_rates(PLANT_LOG, dt=0.01)
    assert rates["steps"] == 6000
    assert rates["steps_per_s"] == 380.0
    assert rates["steady_steps_per_s"] == pytest.approx(400.0)
    assert rates["window"] == {"epoch": [1700000001.0, 1700000003.5], "steps": 1000}


def test_plant_log_rates_without_the_lines_is_empty():
    assert bench.plant_log_rates("[INFO] [1.0] [x.plant_simulator]: started\n", 0.01) == {}


def test_realtime_summary_is_parsed():
    rt = bench.parse_realtime_summary("other line\n" + REALTIME_LINE + "\n")
    assert rt["periods"] == 9990 and rt["missed_periods"] == 10
    assert rt["missed_share"] == pytest.approx(10 / 10000)
    assert rt["period_jitter_ms"] == {"p50": 0.05, "p99": 0.4, "max": 1.2}
    assert rt["work_ms"] == {"p50": 0.3, "p99": 0.8}
    assert rt["command_lag_steps"] == {"0": 9000, "1": 990}
    assert rt["real_time_factor"] == pytest.approx(0.99)
    assert rt["zero_effort_before_first_command"] == 1
    assert bench.parse_realtime_summary("no summary here") is None


def test_child_names_from_command_lines():
    name = bench.ChildCpu._name
    assert name(b"/v/bin/python\0/v/bin/plant_simulator\0--ros-args\0") == "plant_simulator"
    assert name(b"/v/bin/python3\0-m\0space_docking.bench\0--worker\0pong\0{}\0") == \
        "worker:pong"
    assert name(b"/v/bin/bag_recorder\0--ros-args\0") == "bag_recorder"


def test_targets_are_checked_both_ways():
    assert bench._met("fd_over_aba", 4.9) is True
    assert bench._met("fd_over_aba", 5.1) is False
    assert bench._met("recorder_lossless_msgs_per_s", 20000.0) is True
    assert bench._met("realtime_missed_share", 0.001) is False  # "< 0.1 %"
    assert bench._met("fd_over_aba", None) is None


def test_six_joint_realtime_is_compared_with_the_bare_loop_on_one_grid():
    """Two rounds pooled: FL 12 + 8 missed of 4000 + 4000 ticks (20 / 8020), bare 5 + 5 of
    4000 + 4000 (10 / 8010): ratio (20 / 8020) / (10 / 8010) = 1.9975 > 1.5, missed. The
    p99 jitter: FL's (0.30 + 0.40) / 2 = 0.35 ms against the bare loop's taken off the
    1 ms grid (0.25 + 0.25) / 2 = 0.25 ms: 1.4 <= 1.5, met; its |interval - 1 ms| p99s
    (1.0 ms, a missed period counted as jitter) must not be used (ratio 0.35). Catches
    comparing the plant's grid jitter with the bare loop's other definition, and a ratio
    taken per round instead of over the pooled counts."""
    bare = [{"periods": 4000, "missed_periods": 5, "period_jitter_ms": {"p99": 1.0},
             "period_grid_jitter_ms": {"p99": 0.25}}] * 2
    fl = [{"periods": 4000, "missed_periods": 12, "period_jitter_ms": {"p99": 0.30}},
          {"periods": 4000, "missed_periods": 8, "period_jitter_ms": {"p99": 0.40}}]
    fl[1] = {**fl[1], "error": "the state ran away at t = 0.519 s"}  # counted all the same
    c = bench.compare_to_bare(bare, fl)
    assert c["fl_failed_rounds"] == 1 and c["fl_errors"] == ["the state ran away at t = 0.519 s"]
    assert c["missed_share_ratio"] == pytest.approx((20 / 8020) / (10 / 8010))
    assert c["p99_jitter_ratio"] == pytest.approx(1.4)
    assert c["within_target"] == {"missed_share_ratio": False, "p99_jitter_ratio": True}
    rows = [r for r in bench.figures({"mta6_realtime": {**c, "available": True, "rounds": 2,
                                                        "duration": 4.0}})
            if r["key"] and r["key"].startswith("mta6_rt_")]
    assert [(r["key"], r["met"]) for r in rows] == [("mta6_rt_missed_share_ratio", False),
                                                     ("mta6_rt_p99_jitter_ratio", True),
                                                     ("mta6_rt_failed_rounds", False)]
    # nothing missed in either: equal (1), not a division by zero
    zero = [{"periods": 10, "missed_periods": 0, "period_jitter_ms": {"p99": 0.1},
             "period_grid_jitter_ms": {"p99": 0.1}}]
    assert bench.compare_to_bare(zero, zero)["missed_share_ratio"] == 1.0


def test_only_runs_the_sections_named(capsys):
    """``--only``: known names pass in order; an unknown one is one line and exit 2."""
    from space_docking.cli import main
    from space_docking.errors import ConfigError
    assert bench.parse_only("mta6_realtime, mta6") == ("mta6_realtime", "mta6")
    assert bench.parse_only(None) is None
    with pytest.raises(ConfigError, match="--only 'realtime_mta6'"):
        bench.parse_only("realtime_mta6")
    assert main(["bench", "--only", "nope,mta6", "--out", "/tmp/unused.json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "expected sections separated by commas" in err[0]


# ---------------------------------------------------------------- the command (slow)
def _command() -> list[str]:
    exe = Path(sys.executable).parent / "space-docking"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "space_docking.cli"]


@pytest.mark.slow
def test_quick_bench_writes_every_figure(tmp_path, ros_env):
    out = tmp_path / "bench.json"
    proc = subprocess.run(_command() + ["bench", "--quick", "--out", str(out)], env=ros_env,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads(out.read_text())
    assert doc["schema"] == bench.SCHEMA
    assert doc["quick"] is True and doc["command"] == "space-docking bench --quick"
    for key in MACHINE_KEYS:
        assert key in doc["machine"], key
    assert doc["machine"]["nproc"] >= 1 and len(doc["machine"]["load_average"]) == 3

    results = doc["results"]
    for key in SECTIONS:
        sec = results[key]
        assert "failure" not in sec, (key, sec.get("failure"), sec.get("traceback"))
        # A figure is measured, or says why it cannot be (a feature not built yet).
        assert sec["available"] or sec["reason"], key
    assert results["transport"]["round_trips_per_s"] > 0
    assert results["transport"]["latency_us"]["p50"] > 0
    assert results["transport_raw"]["round_trips_per_s"] > 0
    assert results["transport_3d"]["round_trips_per_s"] > 0  # the 3-D critical path alone
    assert results["transport_3d"]["shape"] == "3d"
    for key in ("lockstep", "lockstep_recorded", "lockstep_js_only", "lockstep3d"):
        assert results[key]["steps"] == round(results[key]["duration"] / results[key]["dt"])
        assert results[key]["steps_per_s"] > 0
    pairs = results["lockstep3d"]["pairs"]  # the 3-D ratio: pairs run back to back
    assert len(pairs) == bench.SETTINGS["quick"]["lockstep3d_rounds"]
    for p in pairs:  # both rates leave out their start: the loop's steady window
        assert p["ratio"] == p["steady_steps_per_s"] / p["round_trips_per_s"] > 0
        assert p["ratio_whole_run"] == p["steps_per_s"] / p["round_trips_per_s"] > 0
    assert results["lockstep3d"]["ratio_median"] == sorted(p["ratio"] for p in pairs)[
        len(pairs) // 2]
    assert results["lockstep3d"]["ratio_whole_run_median"] == sorted(
        p["ratio_whole_run"] for p in pairs)[len(pairs) // 2]
    # the bag of the recorded run holds every state: steps + 1 (the initial one), and a
    # state re-published while the plant waited (harmless duplicates)
    assert results["lockstep_recorded"]["bag_joint_states"] >= \
        results["lockstep_recorded"]["steps"] + 1
    assert results["lockstep_recorded"]["bag_effort_commands"] >= \
        results["lockstep_recorded"]["steps"]
    timings = results["inprocess"]["timings_us"]
    for key in ("forward_dynamics", "plant_step", "law_control1", "law_control2"):
        assert timings[key]["best_us"] > 0 and timings[key]["median_us"] >= \
            timings[key]["best_us"]
    if "pinocchio_aba" in timings:  # the same model in both: the same accelerations
        assert results["inprocess"]["fd_vs_aba_rel_diff"] < 1e-9
    for part in ("zoh", "continuous"):
        ode = results["ode"][part]
        assert math.isfinite(ode["ours"]["error"]) and ode["ours"]["wall_s"] > 0
        assert set(ode["solve_ivp"]) >= {"RK45", "DOP853"}
    if results["realtime"]["available"]:
        rt = results["realtime"]
        assert rt["periods"] > 0 and 0.0 <= rt["missed_share"] <= 1.0
        assert set(rt["period_jitter_ms"]) == {"p50", "p99", "max"}
    else:  # then the bare timer loop stands in
        assert results["realtime_bare"]["available"]
    rec = results["recorder"]
    assert [p["rate"] for p in rec["phases"]] == list(bench.SETTINGS["quick"]["recorder_rates"])
    for p in rec["phases"]:
        assert p["recorded"] + p["lost"] == p["sent"]
    if results["sweep"]["available"]:
        assert results["sweep"]["small"]["cases"] > 0
    if results["campaign"]["available"]:
        camp = results["campaign"]
        assert camp["workers_1"]["cases_per_s"] > 0 and camp["workers_2"]["cases_per_s"] > 0
        assert 0 < camp["workers_1"]["core_share"] <= 1.05

    rows = doc["figures"]
    assert {r["section"][:3] for r in rows} >= {"(a)", "(b)", "(c)", "(d)", "(e)", "(f)", "(g)"}
    for r in rows:
        assert set(r) >= {"section", "figure", "value", "unit", "target", "met", "note"}
        assert r["met"] in (True, False, None)
    targets = {r["key"] for r in rows if r["target"]}
    assert targets >= {"lockstep_over_transport", "fd_over_aba", "recorder_lossless_msgs_per_s"}
    # the table on stdout names every section
    for label in ("(a) transport", "(b) lockstep", "(c) in process", "(d) ODE",
                  "(e) real time", "(f) recorder", "(g) sweep"):
        assert label in proc.stdout


def test_profile_loop_says_where_the_time_goes(tmp_path, ros_domain):
    """--profile-loop: both nodes' hot functions timed in the running loop; the parts
    fit in their callbacks (a step and a check inside the plant's command callback)."""
    rows = {r["name"]: r for r in bench.profile_loop(tmp_path, ros_domain, duration=5.0)}
    plant_cb = rows["plant: command callback (all)"]
    assert plant_cb["calls"] == 500
    step = rows["plant: RK4 step (plant_step_lists)"]
    check = rows["plant: check_command"]
    assert step["calls"] == check["calls"] == 500
    assert 0 < step["cpu_us_per_call"] + check["cpu_us_per_call"] < plant_cb["cpu_us_per_call"]
    law = rows["apm_control1: law (effort only; internals after the command)"]
    cb = rows["apm_control1: state callback (all)"]
    assert law["calls"] >= 500 and 0 < law["cpu_us_per_call"] < cb["cpu_us_per_call"]
    assert rows["loop: steps per second"]["steps_per_s"] > 0
    assert "where the lockstep loop's time goes" in bench.format_profile(list(rows.values()))


def test_profile_loop_of_the_free_flyer(tmp_path, ros_domain):
    """--profile-loop space_robot3d_control2: the 3-D loop's plant and control-2 controller
    timed the same way; base/odom is taken once a state inside the joint_states callback."""
    rows = {r["name"]: r for r in bench.profile_loop(tmp_path, ros_domain, duration=3.0,
                                                     scenario="space_robot3d_control2")}
    plant_cb = rows["plant: command callback (all)"]
    assert plant_cb["calls"] == 300
    step, check = rows["plant: RK4 step (plant_step)"], rows["plant: check_command"]
    assert 0 < step["cpu_us_per_call"] + check["cpu_us_per_call"] < plant_cb["cpu_us_per_call"]
    cb = rows["apm_control2: state callback (all)"]
    odom = rows["apm_control2: base/odom taken (a free flyer; all)"]
    assert cb["calls"] >= 300 and odom["calls"] == cb["calls"]
    assert 0 < odom["cpu_us_per_call"] < cb["cpu_us_per_call"]


def test_profile_loop_refuses_a_scenario_it_cannot_time(tmp_path):
    """Only a plant and one APM controller can be profiled: one line naming what runs."""
    from space_docking.errors import ConfigError
    with pytest.raises(ConfigError, match=r"--profile-loop elbow_sine: the scenario runs "
                       r"\['plant_simulator', 'ik_trajectory', 'pd_controller'\]; expected"):
        bench.profile_loop(tmp_path, 0, scenario="elbow_sine")


def test_the_real_time_rows_take_both_kinds_of_cpu_figure():
    """The stack's real-time section reports CPU per period by process (a dict), the bare
    loop's worker as one number for its timer's process: the table writes both (a full
    ``space-docking bench`` ended in a traceback on the bare loop's number)."""
    common = {"available": True, "periods": 1000, "missed_periods": 1, "missed_share": 0.001,
              "period_jitter_ms": {"p50": 0.01, "p99": 0.1, "max": 0.5}}
    rows = bench.figures({
        "realtime": {**common, "cpu_per_period_us": {"plant_simulator": 400.0,
                                                     "apm_control1": 300.0}},
        "realtime_bare": {**common, "cpu_per_period_us": 350.0,
                          "reply_lag_periods": {"0": 999, "1": 1}}})
    notes = {r["figure"]: r["note"] for r in rows if "missed periods" in r["figure"]}
    assert len(notes) == 2
    stack, bare = (n for label, n in sorted(notes.items(), key=lambda kv: "bare" in kv[0]))
    assert "plant 400.0 us, controller 300.0 us" in stack
    assert "CPU per period 350.0 us (the timer's process)" in bare


def test_the_3d_ratio_is_the_median_of_its_pairs():
    """The 3-D loop against the ping-pong (issue 15): the target row is the median of the
    pairs run back to back, not the first loop over the mean of (a): here 0.70, 0.85 and
    0.90 give 0.85 (met) where the first round against (a) is 0.70 (missed)."""
    loop = {"available": True, "record": False, "aux_every": 1, "steps_per_s": 700.0,
            "steady_steps_per_s": 710.0, "cpu_per_step_us": {},
            "pairs": [{"round_trips_per_s": 1000.0, "steps_per_s": 690.0,
                       "steady_steps_per_s": 700.0, "ratio": 0.70, "ratio_whole_run": 0.69},
                      {"round_trips_per_s": 1000.0, "steps_per_s": 840.0,
                       "steady_steps_per_s": 850.0, "ratio": 0.85, "ratio_whole_run": 0.84},
                      {"round_trips_per_s": 1000.0, "steps_per_s": 880.0,
                       "steady_steps_per_s": 900.0, "ratio": 0.90, "ratio_whole_run": 0.88}],
            "ratio_median": 0.85, "ratio_whole_run_median": 0.84}
    pp = {"available": True, "round_trips_per_s": 1000.0, "latency_us": {"p50": 1, "p99": 2}}
    rows = bench.figures({"transport": pp, "lockstep3d": loop})
    (target,) = [r for r in rows if r["key"] == "lockstep3d_over_transport"]
    assert target["value"] == 0.85 and target["met"] is True
    assert "median of 3 pairs" in target["figure"]
    assert "700/1000 = 0.70" in target["note"] and "whole runs 0.840" in target["note"]
    assert "first round against (a): 0.70" in target["note"]


@pytest.mark.parametrize("n_fl, n_bare", [(2, 0), (14, 7), (14, 2), (174, 64), (0, 5), (3, 3)])
def test_the_missed_periods_test_is_scipys_exact_binomial_test(n_fl, n_bare):
    """The six-joint run's missed periods against 1.5 x the bare loop's, as counts: the
    p-value is scipy's one-sided exact binomial test of ``n_fl`` in ``n_fl + n_bare`` at
    ``p = 1.5 / 2.5`` (equal exposures), 1 when FL missed none."""
    from scipy.stats import binomtest
    got = bench.rate_ratio_p_value(n_fl, 20000, n_bare, 20000, 1.5)
    want = binomtest(n_fl, n_fl + n_bare, 0.6, alternative="greater").pvalue if n_fl else 1.0
    assert got == pytest.approx(want, rel=1e-12)
