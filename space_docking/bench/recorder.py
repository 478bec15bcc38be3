"""(f) recorder: the highest publish rate the bag recorder writes without loss."""
from __future__ import annotations

import shutil
from typing import Any

from space_docking.bench.processes import Workers


def bench_recorder(w: Workers, s: dict[str, Any]) -> dict[str, Any]:
    from space_docking.bag import read_bag
    from space_docking.run import executable

    rates = list(s["recorder_rates"])
    topics = [f"flood_{r}" for r in rates]
    bag = w.workdir / "recorder_bag"
    if bag.exists():
        shutil.rmtree(bag)
    cmd = executable("bag_recorder") + ["--ros-args", "-r", "__ns:=/bench",
                                        "-p", f"output:={bag}",
                                        "-p", "topics:=[" + ",".join(topics) + "]"]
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
