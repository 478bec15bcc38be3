"""``space-docking bench``: the stack's speed figures, measured side by side in one run.

Each figure is measured in the same run on the same machine, so that ratios hold even on
a loaded machine whose absolute numbers drift (the JSON keeps the load average before and
after, and the machine):

(a) transport: a bare rclpy ping-pong between two processes with the stack's message
    types, sizes, QoS and executor (sensor_msgs/JointState with 6 names, positions,
    velocities, efforts one way, 3 names and efforts back; RELIABLE; EventsExecutor
    spun with ``spin_once(timeout_sec)``): round trips per second, and the CPU time each
    process spends per round trip. Measured before and after (b) in a full run; (b) is
    compared with their mean. Also with both messages as CDR bytes, as the stack's
    nodes send them (``nodes/wire.py``): (b) against that, too.
(b) lockstep: the docking loop over DDS (``space_robot_control1``; plant and controller
    processes, launched as ``space-docking launch`` does), without and with the bag
    recorder, and with the plant publishing joint_states only (``publish.aux_every: 0``,
    no pose, twist, odometry or clock): steps per second from the plant's first published state to its last (the
    plant's ``run complete`` line), also between its first and last progress lines
    (steady state, start-up transients left out); the ratio to (a); the CPU time each
    process spends per step over the steady window (read from ``/proc``: on a shared
    machine CPU per step moves less with the load than steps per second do). And the 3-D
    study's loop (``space_robot3d_control2``: the Panda free flyer, control 2; issue 15
    asks >= 0.8 of (a)): 5 pairs of a ping-pong as (a) and the loop run back to back, the
    median of their ratios (1 pair with ``--quick``; the loop's steady rate, since the
    ping-pong's leaves out its warm-up too; the whole runs' beside it), and beside it a
    ping-pong of that loop's critical path alone
    (``transport_3d``: joint_states of 7 joints and base/odom one way, paired by stamp,
    7 efforts back, as CDR bytes like the nodes): how much of its own transport the 3-D
    loop keeps.
(c) in process: one forward-dynamics evaluation, one plant step (RK4, effort held) and
    one control-law evaluation (control 1 and 2) [us], against Pinocchio's
    ``aba`` called from Python on the same chain (PX-PY-RZ base, revolute joints). For
    the 3-D robot (the Panda free flyer of ``space_robot3d_control2``): its plant step and
    control law 2 against ``aba`` on its model (issue 15 asks <= 6 and <= 10), and the
    step's floor (its four ``aba`` and four ``integrate`` calls alone).
(d) ODE: the in-process docking simulation against scipy's ``solve_ivp`` on the same
    closed loop at equal accuracy, both errors against a fine reference:
    ``zoh``: the project's loop (``sim.simulate``: effort held over each 0.01 s period,
    one RK4 step per period) against ``solve_ivp`` restarted on every period with the
    same held effort (reference: the same loop with 64 RK4 substeps);
    ``continuous``: the law applied continuously (evaluated at every stage), fixed-step
    RK4 at 0.01 s against adaptive ``solve_ivp`` over the whole run (reference: DOP853
    at rtol 1e-12). For each method the loosest tolerance (rtol 1e-3, 1e-4, ...) whose
    error is no larger than the fixed-step one (errors below 1e-12 count as round-off,
    equal) is timed.
(e) real time at 1 kHz: the plant in ``mode: realtime`` (dt 1 ms) and the controller in
    separate processes, 60 s (10 s with ``--quick``), as ``space-docking launch
    --realtime`` runs them (``thread_priority: 50``, SCHED_FIFO when permitted): period
    jitter ``|interval - dt|`` p50/p99/max and the share of missed periods, from the
    plant's report; beside it (20 s; with ``--quick`` only when the plant has no real-time
    mode) a bare 1 kHz timer loop with a reply from a second process (DESIGN.md's
    measurement), at the same priority; and the stack again with ``--keep-cpus-awake``
    (a ``SCHED_IDLE`` spinner per CPU, :mod:`space_docking.cpu_awake`). ``mta6_realtime``:
    the six-joint arm with FL at 1 kHz (``launch mta6_alpha_sweep --realtime``) and the
    bare timer loop interleaved in the same run (bare, FL, bare, FL, ...: 5 rounds of 4 s,
    the scenario's one sweep; 1 round with ``--quick``), their missed shares and p99
    jitters and the ratios FL / bare (issue 16 asks <= 1.5).
(f) recorder: a publisher process at increasing rates (JointState as the plant sends
    it) into the ``bag_recorder`` process; the bag is read back (:func:`read_bag`) and
    counted per rate: the highest rate recorded with nothing lost.
(g) sweep: the elbow frequency sweep (:func:`space_docking.analysis.sweep.run_sweep`),
    batched against case by case on the same small grid, and the full sweep batched
    (the case-by-case full sweep extrapolated from the small grid).
(h) campaign: ``space-docking campaign``'s Dask engine on 60 s docking cases (20 s with
    ``--quick``): throughput with 2 local workers over 1, and the engine's overhead per
    case against the case's own compute (:mod:`space_docking.bench.campaign`).

``space-docking bench --only mta6_realtime,mta6`` runs only the sections named (the JSON
and the table then hold those).

The helper processes are this package run as ``python -m space_docking.bench --worker
NAME CONFIG_JSON``; every one runs with loopback discovery on the bench's own domain
(:func:`space_docking.run.dds_env`) and is stopped before the bench returns.

Modules: ``common`` (schema, targets, run sizes, machine, timing), ``processes`` (the
helper processes from the parent's side), one per figure group (``transport`` (a),
``lockstep`` (b), ``numerics`` (c) and (d), ``realtime`` (e), ``recorder`` (f),
``sweep`` (g), ``campaign`` (h)), ``workers`` (the helper processes' own code), ``table`` (the rows,
the printed table) and ``suite`` (the run and the command). Every name is also
available here, as ``space_docking.bench.NAME``.
"""
# ruff: noqa: F401 - the package's names, as the single module had them
from space_docking.bench.common import (
    _cpu_model, _git_revision, _json_default, machine_info, NotAvailable, NS, percentiles,
    RESULT_PREFIX, SCENARIO, SCHEMA, SETTINGS, TARGETS, time_side_by_side, _version)
from space_docking.bench.processes import _bench_domain, ChildCpu, Workers
from space_docking.bench.transport import bench_transport
from space_docking.bench.lockstep import (
    bench_lockstep, bench_lockstep3d, _COMPLETE, _cpu_per_step, format_profile,
    plant_log_rates, profile_loop,
    _PROGRESS)
from space_docking.bench.numerics import (
    ATOL_OVER_RTOL, bench_inprocess, bench_ode, docking_state, _match_accuracy, _max_err,
    pinocchio_chain, ROUNDOFF, TOLERANCES)
from space_docking.bench.realtime import (
    bench_realtime_bare, bench_realtime_mta6, bench_realtime_stack, compare_to_bare,
    rate_ratio_p_value,
    parse_realtime_summary, realtime_available,
    _RT_FACTOR, _RT_JITTER, _RT_LAG, _RT_LINE, _RT_WORK)
from space_docking.bench.recorder import bench_recorder
from space_docking.bench.sweep import bench_sweep
from space_docking.bench.campaign import bench_campaign
from space_docking.bench.suite import cmd_bench, parse_only, run_bench, _section, SECTIONS
from space_docking.bench.table import figures, _fmt, format_table, _get, _jsonable, _met
from space_docking.bench.workers import (
    COMMAND_NAMES, DT_NS, _ros, _state_message, STATE_NAMES, _wait_matched, worker_flood,
    worker_main, worker_ping, worker_pong, worker_timer, WORKERS)
