"""A recorded run back from its bag: states, efforts, the law's internals, the configuration.

The bag describes its own run: the launcher stores the resolved plant and
controller parameters in the MCAP metadata record, so the plant's model, the
target, the wall and the schedule are rebuilt from the bag alone.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from space_docking.bag import read_bag
from space_docking.errors import SpaceDockingError
from space_docking.sim.config import ControllerConfig, PlantConfig, controller_config, \
    plant_config
from space_docking.sim.loop import Trajectory


@dataclass
class RecordedRun:
    bag_path: Path
    trajectory: Trajectory
    plant: PlantConfig | None
    controller: ControllerConfig | None
    metadata: dict[str, str]
    truncated: bool
    recovered: bool
    duplicates: int
    plant_report: dict | None = None

    @property
    def sim_time(self) -> float:
        t = self.trajectory.t
        return float(t[-1] - t[0]) if t.size else 0.0


def _stamp_ns(msg) -> int:
    st = msg.header.stamp
    return st.sec * 1_000_000_000 + st.nanosec


def _by_stamp(items):
    """First message per stamp (a lockstep plant re-publishes while it waits)."""
    out = {}
    dup = 0
    for _, msg in items:
        k = _stamp_ns(msg)
        if k in out:
            dup += 1
            continue
        out[k] = msg
    return out, dup


def _topic(bag, ns: str, name: str) -> str | None:
    full = f"{ns}/{name}" if not name.startswith("/") else name
    return full if full in bag.topics else None


def load_run(path: str | Path) -> RecordedRun:
    """Read a bag recorded by ``space-docking launch`` into a :class:`RecordedRun`."""
    bag = read_bag(path)
    meta = dict(bag.metadata)
    ns = meta.get("namespace", "")
    ns = "/" + ns.strip("/") if ns.strip("/") else ""
    js_topic = _topic(bag, ns, "joint_states")
    if js_topic is None:
        cands = [t for t in bag.topics if t.endswith("/joint_states")]
        if not cands:
            raise SpaceDockingError(f"bag {path}: no joint_states topic (topics: "
                                    f"{', '.join(sorted(bag.topics))})")
        js_topic = cands[0]
        ns = js_topic[: -len("/joint_states")]
    states, dup = _by_stamp(bag.messages(js_topic))
    if not states:
        raise SpaceDockingError(f"bag {path}: {js_topic} holds no messages")
    keys = sorted(states)
    first = states[keys[0]]
    names = tuple(first.name)
    t = np.array([k * 1e-9 for k in keys])
    q = np.array([np.asarray(states[k].position, dtype=float) for k in keys])
    v = np.array([np.asarray(states[k].velocity, dtype=float) for k in keys])

    pc = cc = None
    if "plant_parameters" in meta:
        pc = plant_config(json.loads(meta["plant_parameters"]))
    if "controller_parameters" in meta and meta.get("controller"):
        cc = controller_config(meta["controller"], json.loads(meta["controller_parameters"]))
    actuated = tuple(pc.model.actuated_joints) if pc else names[len(names) - len(first.effort):]
    odom_missing = 0
    if pc is not None and getattr(pc.model, "base", "") == "free_flyer":
        # a free flyer's state is two messages of one stamp: the arm joints in joint_states,
        # the base pose and twist (base frame) in base/odom
        odom_topic = _topic(bag, ns, "base/odom")
        odoms = _by_stamp(bag.messages(odom_topic))[0] if odom_topic else {}
        odom_missing = sum(k not in odoms for k in keys)
        keys = [k for k in keys if k in odoms]
        if not keys:
            raise SpaceDockingError(f"bag {path}: no base/odom message pairs with "
                                    f"{js_topic} (a free flyer's base travels there)")
        qs, vs = [], []
        for k in keys:
            o = odoms[k]
            p, r = o.pose.pose.position, o.pose.pose.orientation
            lin, ang = o.twist.twist.linear, o.twist.twist.angular
            qk, vk = pc.model.join_state(states[k].position, states[k].velocity,
                                         (p.x, p.y, p.z, r.x, r.y, r.z, r.w),
                                         (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z))
            qs.append(qk)
            vs.append(vk)
        t = np.array([k * 1e-9 for k in keys])
        q, v = np.array(qs), np.array(vs)
        names = tuple(pc.model.joint_names)

    cmd_topic = _topic(bag, ns, "effort_command")
    n_act = len(actuated)
    tau = np.full((len(keys), n_act), np.nan)
    if cmd_topic is not None:
        cmds, _ = _by_stamp(bag.messages(cmd_topic))
        index = {n: i for i, n in enumerate(actuated)}
        for row, k in enumerate(keys):
            c = cmds.get(k)
            if c is not None and len(c.name) == n_act:
                for n, e in zip(c.name, c.effort):
                    if n in index:
                        tau[row, index[n]] = e
    else:  # fall back on the effort the plant reports applying (one step later)
        eff = np.array([np.asarray(states[k].effort, dtype=float) for k in keys])
        tau[:-1] = eff[1:, -n_act:]

    info: dict[str, np.ndarray] = {}
    ctrl = meta.get("controller")
    info_topic = _topic(bag, ns, f"{ctrl}/internals") if ctrl else None
    if info_topic is None:
        cands = [x for x in bag.topics if x.endswith("/internals")]
        info_topic = cands[0] if cands else None
    if info_topic is not None:
        msgs, _ = _by_stamp(bag.messages(info_topic))
        labels = list(msgs[keys[0]].name) if keys[0] in msgs else (
            list(next(iter(msgs.values())).name) if msgs else [])
        for j, label in enumerate(labels):
            info[label] = np.array([msgs[k].position[j] if k in msgs else np.nan
                                    for k in keys])

    complete = not (bag.truncated or bag.recovered)
    note = ""
    if pc is not None:
        expected = pc.steps + 1
        if len(keys) < expected:
            complete = False
            note = (f"the bag holds {len(keys)} of {expected} states: sim time "
                    f"{t[0]:.3f}-{t[-1]:.3f} s of {pc.steps * pc.dt:g} s")
    if odom_missing:
        note = (note + "; " if note else "") + (f"{odom_missing} joint_states without their "
                                                "base/odom left out")
    if bag.truncated:
        note = (note + "; " if note else "") + "the recorder was killed (file cut short)"
    if bag.recovered:
        note = (note + "; " if note else "") + "the bag was recovered by repair"
    report = None
    rep_topic = _topic(bag, ns, "plant_simulator/run_report")
    if rep_topic is not None and bag.topics[rep_topic].message_count:
        try:
            report = json.loads(bag.messages(rep_topic)[-1][1].data)
        except ValueError:
            report = None
    if report is not None and report.get("outcome") not in (None, "complete"):
        complete = False
        note = (note + "; " if note else "") + (f"the plant ended the run: "
                                                f"{report.get('outcome')}"
                                                + (f" ({report['error']})"
                                                   if report.get("error") else ""))
    traj = Trajectory(names, actuated, t, q, v, tau, info, complete, note)
    return RecordedRun(Path(path), traj, pc, cc, meta, bag.truncated, bag.recovered, dup,
                       report)
