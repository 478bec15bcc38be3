"""(f) recorder: the highest publish rate the bag recorder writes without loss; its CPU per
message when six topics come at 1 kHz each, as in a 1 kHz run."""
from __future__ import annotations

import shutil
from typing import Any

from space_docking.bench.processes import ChildCpu, Workers


def _recorder_command(w: Workers, name: str, topics: list[str]):
    """The bag folder ``name`` in the bench's folder (emptied) and the command of a
    recorder of ``topics`` (in /bench) into it."""
    from space_docking.run import executable
    bag = w.workdir / name
    if bag.exists():
        shutil.rmtree(bag)
    return bag, executable("bag_recorder") + [
        "--ros-args", "-r", "__ns:=/bench", "-p", f"output:={bag}",
        "-p", "topics:=[" + ",".join(topics) + "]"]


def bench_recorder(w: Workers, s: dict[str, Any]) -> dict[str, Any]:
    from space_docking.bag import read_bag

    rates = list(s["recorder_rates"])
    topics = [f"flood_{r}" for r in rates]
    bag, cmd = _recorder_command(w, "recorder_bag", topics)
    w.start("bag_recorder", cmd)
    w.worker("flood", "flood", {"rates": rates, "phase": s["recorder_phase"], "gap": 1.5})
    try:
        sent = w.result("flood", timeout=60.0 + len(rates) * (s["recorder_phase"] + 10.0))
    finally:
        w.stop("bag_recorder")  # SIGINT: drain, close the bag
    b = read_bag(bag)
    phases = []
    for r, topic in zip(rates, topics):
        ph = sent["phases"][str(r)]
        name = f"/bench/{topic}"
        got = b.topics[name].message_count if name in b.topics else 0
        phases.append({"rate": r, "sent": ph["sent"], "achieved_rate": ph["achieved_rate"],
                       "recorded": got, "lost": ph["sent"] - got})
    lossless = [p["achieved_rate"] for p in phases if p["lost"] == 0]
    return {"message": "sensor_msgs/JointState, 6 names/positions/velocities/efforts",
            "qos": "RELIABLE, KEEP_LAST 1000 (as joint_states)", "phase_s": s["recorder_phase"],
            "phases": phases, "bag_truncated": b.truncated,
            "lossless_msgs_per_s": max(lossless) if lossless else 0.0,
            "all_lossless": all(p["lost"] == 0 for p in phases),
            # the publisher fell short of the highest rate asked for (the limit is its own)
            "publisher_limited": phases[-1]["achieved_rate"] < 0.95 * phases[-1]["rate"]}


def bench_recorder_paced(w: Workers, s: dict[str, Any]) -> dict[str, Any]:
    """The recorder's CPU per message [us] (its process, DDS threads included) while
    ``recorder_paced_topics`` topics come at 1 kHz each for ``recorder_paced_duration`` s,
    all in one tick: a 1 kHz run's load, where every message finds the recorder idle."""
    from space_docking.bag import read_bag

    n, duration = int(s["recorder_paced_topics"]), float(s["recorder_paced_duration"])
    topics = [f"paced_{k}" for k in range(n)]
    bag, cmd = _recorder_command(w, "recorder_paced_bag", topics)
    with ChildCpu() as cpu:
        w.start("bag_recorder_paced", cmd)
        w.worker("paced", "paced", {"topics": n, "rate": 1000.0, "duration": duration})
        try:
            sent = w.result("paced", timeout=90.0 + duration)
            t0, t1 = sent["window_epoch"]
            per_msg = cpu.per_event("bag_recorder", t0, t1, sent["sent"])
        finally:
            w.stop("bag_recorder_paced")
    b = read_bag(bag)
    got = sum(b.topics[name].message_count for name in (f"/bench/{t}" for t in topics)
              if name in b.topics)
    return {"topics": n, "rate_per_topic": 1000.0, "duration": duration, "sent": sent["sent"],
            "recorded": got, "lost": sent["sent"] - got, "cpu_per_message_us": per_msg}
