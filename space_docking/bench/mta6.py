"""The six-joint wind-tunnel arm's in-process speed figures (issue 16), side by side:

- one ``pin.rnea`` call on the arm's Pinocchio model (the unit of the control laws);
- one evaluation of each tracking law on the controller's (nominal) model at a state of
  ``mta6_alpha_sweep`` (t = 1 s): PD (``G``: one ``computeGeneralizedGravity``), PD + FF
  (``H``, ``C v``, ``G`` at the reference), FL (``crba``, ``rnea`` without gravity,
  ``G``), SMC (``crba``, ``computeCoriolisMatrix``, ``G``), with the payload written into
  the working model at each new ``t``;
- one ``pin.aba`` call and one plant step (RK4 with the effort held: four forward
  dynamics at three times, the payload body written at each new one), time advancing
  from call to call as in a run (two new times per step); and the same step at one time
  over and over (``plant_step_same_t``: its bodies cached, the step without the payload
  writes);

and the ratios FL / rnea (target <= 10) and step / aba (target <= 6).

``python -m space_docking.bench.mta6`` prints them (also part of ``space-docking bench``).
"""
from __future__ import annotations

import itertools
import json
import sys
from typing import Any, Callable

import numpy as np

from space_docking.bench.common import time_side_by_side

TARGETS = {"fl_over_rnea": 10.0, "step_over_aba": 6.0}
LAWS = ("pd_controller", "pd_feedforward_controller", "feedback_linearization_controller",
        "sliding_mode_controller")


def bench_mta6(s: dict[str, Any]) -> dict[str, Any]:
    import pinocchio as pin

    from space_docking.run import configs, reference_for
    from space_docking.scenario import load_scenario
    from space_docking.sim.integrate import plant_step

    t = 1.0
    sc0 = load_scenario("mta6_alpha_sweep")
    over = {"ik_trajectory": {"planning.duration": 1.5}}
    laws = {}
    pc = None
    for name in LAWS:
        sc = sc0.with_controller(name)
        pc, cc = configs(sc, over)
        laws[name] = cc
    ref = reference_for(sc0, pc, over)
    m = pc.model
    q, qd, qdd = (np.asarray(x, dtype=float) for x in ref(t))
    v = qd.copy()
    rng = np.random.default_rng(0)
    q = q + rng.normal(0.0, 1e-3, q.size)  # off the reference, as in a run
    tau = np.asarray(m.inverse_dynamics(q, v, qdd, t), dtype=float)
    pm, pd_ = m.model, m.model.createData()
    clock = itertools.count(1)
    fns: dict[str, Callable[[], Any]] = {
        "pinocchio_rnea": lambda: pin.rnea(pm, pd_, q, v, qdd),
        "pinocchio_aba": lambda: pin.aba(pm, pd_, q, v, tau),
        # as in a run: each step starts where the last ended, so the payload body is
        # written at two new times per step (t + dt/2, t + dt; t is the last step's end)
        "plant_step": lambda: plant_step(m, t + next(clock) * pc.dt, q, v, tau, pc.dt, 1),
        # the same step at one time over and over: its three bodies stay cached, so this
        # is the step without the payload writes
        "plant_step_same_t": lambda: plant_step(m, t, q, v, tau, pc.dt, 1),
    }
    r = (q - 1e-3, qd, qdd)
    for name, cc in laws.items():
        fns[name] = (lambda law=cc.law: law(t, q, v, r))
    calls = max(1, s.get("micro_calls", 300) // 4)
    tm = time_side_by_side(fns, calls, s.get("micro_repeats", 5))
    rnea, aba = tm["pinocchio_rnea"]["best_us"], tm["pinocchio_aba"]["best_us"]
    out = {"timings_us": tm, "n": m.n, "payload_varying": not m.payload.is_constant,
           "fl_over_rnea": tm["feedback_linearization_controller"]["best_us"] / rnea,
           "smc_over_rnea": tm["sliding_mode_controller"]["best_us"] / rnea,
           "step_over_aba": tm["plant_step"]["best_us"] / aba,
           "step_same_t_over_aba": tm["plant_step_same_t"]["best_us"] / aba,
           "targets": TARGETS}
    out["within_targets"] = {k: out[k] <= v for k, v in TARGETS.items()}
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    quick = "--quick" in argv
    res = bench_mta6({"micro_calls": 300 if quick else 1000,
                      "micro_repeats": 5 if quick else 15})
    for k, v in res["timings_us"].items():
        print(f"{k:36s} {v['best_us']:9.1f} us best  {v['median_us']:9.1f} us median")
    print(json.dumps({k: res[k] for k in ("fl_over_rnea", "smc_over_rnea", "step_over_aba",
                                          "step_same_t_over_aba", "within_targets")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
