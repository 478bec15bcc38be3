"""A 3-D docking run launched over DDS (processes), recorded and reported from the bag alone:
the free flyer's state rebuilt from joint_states + base/odom, the 3-D figures, the same
metrics as the in-process run (issue 15: ``launch`` and ``report`` for the 3-D study).

Catches a bag reader that takes joint_states for the whole state (a 7-joint vector where
the model wants 14 coordinates), a report drawing the planar figures from a 3-D pose, and a
recorded run whose numbers differ from the in-process one.
"""
import os

import pytest

from space_docking.analysis.report import report_bag
from space_docking.run import launch_scenario, simulate_scenario
from test_report import _close

DURATION = 5.0  # 500 states: enough to cover the motion's start, cheap over DDS
FIGURES = {"distance.png", "speed_vs_distance.png", "attitude_error.png", "motion3d.png",
           "efforts.png", "lyapunov.png", "joints.png"}


@pytest.fixture(scope="module")
def launched(tmp_path_factory):
    out = tmp_path_factory.mktemp("launch3d")
    domain = 130 + (os.getpid() * 11 + 7) % 90
    return launch_scenario("space_robot3d_control2", out,
                           {"plant_simulator": {"duration": DURATION}}, domain_id=domain,
                           timeout=180)


def test_report_of_a_3d_bag(launched, tmp_path):
    assert launched.ok, launched.returncodes
    rep = report_bag(launched.bag, tmp_path / "report")
    assert FIGURES <= {f.name for f in rep.figures}
    ref = simulate_scenario("space_robot3d_control2",
                            {"plant_simulator": {"duration": DURATION}}).metrics
    got = {k: rep.metrics[k] for k in ref}
    _close(got, ref)
    assert rep.metrics["states"] == int(DURATION / 0.01) + 1
