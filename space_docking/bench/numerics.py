"""(c) in process (dynamics, plant step, laws against Pinocchio) and (d) the ODE
integration against scipy's ``solve_ivp``."""
from __future__ import annotations

import time
from typing import Any, Callable, Sequence

import numpy as np

from space_docking.bench.common import SCENARIO, time_side_by_side


def pinocchio_chain(model):
    """The planar chain in Pinocchio: PX, PY, RZ base joints, then revolute RZ joints; each
    body a point mass at mid-length with its planar inertia (as test_space_robot_model)."""
    import pinocchio as pin

    pm = pin.Model()
    pm.gravity = pin.Motion.Zero()
    eye = pin.SE3.Identity()

    def body(mass, lever, izz):
        return pin.Inertia(mass, np.array([lever, 0.0, 0.0]), np.diag([izz / 2, izz / 2, izz]))

    jx = pm.addJoint(0, pin.JointModelPX(), eye, "base_x")
    jy = pm.addJoint(jx, pin.JointModelPY(), eye, "base_y")
    parent = pm.addJoint(jy, pin.JointModelRZ(), eye, "base_yaw")
    pm.appendBodyToJoint(parent, body(model.masses[0], 0.0, model.inertias[0]), eye)
    offset = model.lengths[0] / 2.0
    for i in range(1, model.masses.size):
        place = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        parent = pm.addJoint(parent, pin.JointModelRZ(), place, f"joint_{i}")
        pm.appendBodyToJoint(parent, body(model.masses[i], model.lengths[i] / 2.0,
                                          model.inertias[i]), eye)
        offset = model.lengths[i]
    return pm, pm.createData()


def docking_state(pc, cc, t: float = 10.0):
    """A state of the reference docking run at ``t`` (in process), and the effort there."""
    from space_docking.sim.loop import simulate
    traj = simulate(pc.model, cc.law, pc.q0, pc.v0, pc.dt, t)
    return traj.q[-1].copy(), traj.v[-1].copy(), traj.tau[-1].copy()


def bench_inprocess(s: dict[str, Any]) -> dict[str, Any]:
    from space_docking.run import configs
    from space_docking.scenario import load_scenario
    from space_docking.sim.integrate import plant_step

    pc, cc1 = configs(load_scenario("space_robot_control1"))
    _, cc2 = configs(load_scenario("space_robot_control2"))
    model = pc.model
    q, v, tau = docking_state(pc, cc1)
    law1, law2 = cc1.law, cc2.law
    fns: dict[str, Callable[[], Any]] = {
        "forward_dynamics": lambda: model.forward_dynamics(q, v, tau, 10.0),
        "plant_step": lambda: plant_step(model, 10.0, q, v, tau, pc.dt, 1),
        "law_control1": lambda: law1(10.0, q, v, None),
        "law_control2": lambda: law2(10.0, q, v, None),
        "end_effector": lambda: model.end_effector(q),
        "task_jacobian": lambda: model.task_jacobian(q),
    }
    out: dict[str, Any] = {"state_t": 10.0, "n": model.n}
    try:
        import pinocchio as pin
        pm, pdata = pinocchio_chain(model)
        tau_full = model.input_matrix @ tau
        fns["pinocchio_aba"] = lambda: pin.aba(pm, pdata, q, v, tau_full)
        ref = np.array(pin.aba(pm, pdata, q, v, tau_full))
        ours = model.forward_dynamics(q, v, tau)
        out["fd_vs_aba_rel_diff"] = float(np.max(np.abs(ours - ref)) / np.max(np.abs(ref)))
        out["pinocchio"] = pin.__version__
    except ImportError:
        out["pinocchio"] = None
    out["timings_us"] = time_side_by_side(fns, s["micro_calls"], s["micro_repeats"])
    t = out["timings_us"]
    if "pinocchio_aba" in t:
        out["fd_over_aba"] = t["forward_dynamics"]["best_us"] / t["pinocchio_aba"]["best_us"]
        out["fd_over_aba_median"] = (t["forward_dynamics"]["median_us"]
                                     / t["pinocchio_aba"]["median_us"])
    out["urdf3d"] = bench_inprocess_3d(s)
    return out


def bench_inprocess_3d(s: dict[str, Any]) -> dict[str, Any]:
    """The 3-D study's robot (a URDF model: the Panda free flyer of
    ``space_robot3d_control2``) at a state of its docking run (t = 10 s): one ``pin.aba``
    call on its model, one forward-dynamics evaluation, one plant step (RK4 in mixed
    coordinates, four evaluations) and one control-2 evaluation, side by side [us], and
    the step's and the law's ratios to the aba call (issue 15's speed figures; best of the
    rounds and median). ``step_floor``: the step's four ``aba`` and four ``integrate``
    calls alone, on the model it steps (what no Python around them can go below)."""
    import pinocchio as pin
    from space_docking.run import configs
    from space_docking.scenario import load_scenario
    from space_docking.sim.integrate import plant_step

    pc, cc = configs(load_scenario("space_robot3d_control2"))
    m = pc.model
    q, v, tau = docking_state(pc, cc)
    full = m.input_matrix @ tau
    mm, dm = getattr(m, "_mixed", m.model), getattr(m, "_mixed_data", m.data)
    aba, integrate = pin.aba, pin.integrate

    def floor():  # what the step cannot do without: its 4 aba and 4 integrate calls
        aba(mm, dm, q, v, full), aba(mm, dm, q, v, full)
        aba(mm, dm, q, v, full), aba(mm, dm, q, v, full)
        integrate(mm, q, v), integrate(mm, q, v), integrate(mm, q, v), integrate(mm, q, v)

    fns: dict[str, Callable[[], Any]] = {
        "pinocchio_aba": lambda: aba(m.model, m.data, q, v, full),
        "forward_dynamics": lambda: m.forward_dynamics(q, v, tau),
        "plant_step": lambda: plant_step(m, 10.0, q, v, tau, pc.dt, 1),
        "step_floor": floor,
        "law_control2": lambda: cc.law(10.0, q, v, None),
    }
    t = time_side_by_side(fns, max(1, s["micro_calls"] // 4), s["micro_repeats"])
    from space_docking.models import native
    out: dict[str, Any] = {"timings_us": t, "nq": m.nq, "nv": m.nv,
                           "step_floor": "4 pin.aba + 4 pin.integrate on the step's model",
                           "native": native.status()}
    for key, name in (("step", "plant_step"), ("law2", "law_control2"),
                      ("floor", "step_floor")):
        out[f"{key}_over_aba"] = t[name]["best_us"] / t["pinocchio_aba"]["best_us"]
        out[f"{key}_over_aba_median"] = t[name]["median_us"] / t["pinocchio_aba"]["median_us"]
    return out


TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11)
ATOL_OVER_RTOL = 1e-3  # atol = rtol * 1e-3 [m, rad, m/s, rad/s]
ROUNDOFF = 1e-12  # [m, rad, m/s, rad/s] errors below this are round-off (states ~10): equal


def _max_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def bench_ode(s: dict[str, Any]) -> dict[str, Any]:
    from scipy.integrate import solve_ivp

    from space_docking.run import configs
    from space_docking.scenario import load_scenario
    from space_docking.sim.loop import simulate

    pc, cc = configs(load_scenario(SCENARIO))
    model, law, dt, n = pc.model, cc.law, pc.dt, pc.model.n
    fd = model.forward_dynamics
    out: dict[str, Any] = {"scenario": SCENARIO, "dt": dt,
                           "error_measure": "max |x - x_ref| over the states at every period "
                                    "(zoh) or every 0.1 s (continuous), x = (q, v)",
                           "atol_over_rtol": ATOL_OVER_RTOL}

    # --- zoh: the project's loop against solve_ivp restarted on every period
    T = s["ode_zoh_duration"]
    t0 = time.perf_counter()
    ours = simulate(model, law, pc.q0, pc.v0, dt, T)
    t_ours = time.perf_counter() - t0
    ref = simulate(model, law, pc.q0, pc.v0, dt, T, substeps=64)
    X_ref = np.hstack([ref.q, ref.v])
    err_ours = _max_err(np.hstack([ours.q, ours.v]), X_ref)

    def zoh_ivp(method: str, rtol: float):
        x = np.concatenate([pc.q0, pc.v0])
        X = np.empty((ref.t.size, 2 * n))
        nfev = 0
        for k in range(ref.t.size):
            t = ref.t[k]
            X[k] = x
            tau = np.asarray(law(t, x[:n], x[n:], None)[0], dtype=float)
            if k == ref.t.size - 1:
                break
            sol = solve_ivp(lambda tt, y: np.concatenate([y[n:], fd(y[:n], y[n:], tau, tt)]),
                            (t, ref.t[k + 1]), x, method=method, rtol=rtol,
                            atol=rtol * ATOL_OVER_RTOL)
            x = sol.y[:, -1]
            nfev += sol.nfev
        return X, nfev

    out["zoh"] = {"duration": T, "periods": int(ours.t.size - 1),
                  "reference": "sim.simulate with 64 RK4 substeps per period",
                  "ours": {"method": "RK4, 1 step per period (sim.simulate)",
                           "wall_s": t_ours, "error": err_ours,
                           "rhs_evaluations": 4 * int(ours.t.size - 1)},
                  "solve_ivp": _match_accuracy(
                      lambda m, r: zoh_ivp(m, r), X_ref, err_ours, ("RK45", "DOP853"))}

    # --- continuous: the law at every stage, fixed-step RK4 against adaptive solve_ivp
    T = s["ode_continuous_duration"]
    steps = int(round(T / dt))
    every = max(1, int(round(0.1 / dt)))
    t_eval = np.arange(0, steps + 1, every) * dt

    def rhs(t, y):
        q, v = y[:n], y[n:]
        return np.concatenate([v, fd(q, v, law(t, q, v, None)[0], t)])

    def rk4_continuous():
        x = np.concatenate([pc.q0, pc.v0])
        X = [x]
        for k in range(steps):
            t = k * dt
            k1 = rhs(t, x)
            k2 = rhs(t + dt / 2, x + dt / 2 * k1)
            k3 = rhs(t + dt / 2, x + dt / 2 * k2)
            k4 = rhs(t + dt, x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if (k + 1) % every == 0:
                X.append(x)
        return np.array(X)

    t0 = time.perf_counter()
    X_rk4 = rk4_continuous()
    t_rk4 = time.perf_counter() - t0
    x0 = np.concatenate([pc.q0, pc.v0])
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-14,
                    t_eval=t_eval)
    X_ref = sol.y.T
    err_rk4 = _max_err(X_rk4, X_ref)

    def cont_ivp(method: str, rtol: float):
        r = solve_ivp(rhs, (0.0, t_eval[-1]), x0, method=method, rtol=rtol,
                      atol=rtol * ATOL_OVER_RTOL, t_eval=t_eval)
        return r.y.T, r.nfev

    out["continuous"] = {"duration": T, "reference": "solve_ivp DOP853, rtol 1e-12, atol 1e-14",
                         "ours": {"method": f"RK4, fixed step {dt:g} s, law at every stage",
                                  "wall_s": t_rk4, "error": err_rk4,
                                  "rhs_evaluations": 4 * steps},
                         "solve_ivp": _match_accuracy(cont_ivp, X_ref, err_rk4,
                                                      ("RK45", "DOP853", "LSODA"))}
    for key in ("zoh", "continuous"):
        part = out[key]
        part["target_error"] = max(part["ours"]["error"], ROUNDOFF)
        best = [m for m in part["solve_ivp"].values() if m.get("matched")]
        if best:
            fastest = min(best, key=lambda m: m["wall_s"])
            part["fastest_matched"] = fastest["method"]
            part["solve_ivp_over_ours"] = fastest["wall_s"] / part["ours"]["wall_s"]
    return out


def _match_accuracy(run, X_ref, target_err: float, methods: Sequence[str]) -> dict[str, Any]:
    """For each method, the loosest tolerance of :data:`TOLERANCES` whose error is at most
    ``target_err`` (or :data:`ROUNDOFF`, when that is larger), timed; the tolerances tried
    on the way are listed."""
    target_err = max(target_err, ROUNDOFF)
    out: dict[str, Any] = {}
    for method in methods:
        tried = []
        entry: dict[str, Any] = {"method": method, "matched": False}
        for rtol in TOLERANCES:
            t0 = time.perf_counter()
            try:
                X, nfev = run(method, rtol)
            except Exception as err:  # noqa: BLE001 - a method that fails on this ODE
                tried.append({"rtol": rtol, "failed": str(err)[:200]})
                continue
            wall = time.perf_counter() - t0
            err = _max_err(X, X_ref) if X.shape == X_ref.shape else float("inf")
            tried.append({"rtol": rtol, "error": err, "wall_s": wall, "nfev": int(nfev)})
            if err <= target_err:
                entry.update(matched=True, rtol=rtol, error=err, wall_s=wall, nfev=int(nfev))
                break
        entry["tried"] = tried
        out[method] = entry
    return out
