"""What every node's ``main`` shares: init, spin with EventsExecutor, clean exit codes."""
from __future__ import annotations

import gc
import math
import os
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException

from space_docking import transport
from space_docking.errors import ConfigError, SpaceDockingError

EXIT_OK, EXIT_RUN_ERROR, EXIT_CONFIG_ERROR = 0, 1, 2


def make_executor(context=None):
    """``rclpy.experimental.EventsExecutor`` (DESIGN.md, "Executors")."""
    from rclpy.experimental import EventsExecutor
    return EventsExecutor(context=context)


def unspun_node(owner, suffix: str):
    """A second node in ``owner``'s process that no executor spins, for subscriptions read by
    :func:`take_waiting`: a message that arrives waits in the reader and wakes no Python thread
    (on a 2-vCPU VM a wake per message cost more than the work; docs/performance.md, "The
    recorder at 1 kHz"). Named ``_<owner>_<suffix>`` (hidden from ``ros2 node list``), in
    ``owner``'s namespace, without the process's remappings (give it resolved topic names),
    rosout or parameter services."""
    return rclpy.create_node(
        f"_{owner.get_name()}_{suffix}", namespace=owner.get_namespace(), context=owner.context,
        use_global_arguments=False, enable_rosout=False, start_parameter_services=False)


def bytes_publisher(pub):
    """``pub.publish`` for CDR bytes without rclpy's Python wrapper around it (a type check
    and a handle guard: 2.3 of its 4.4 µs a call here): the publisher handle's own
    ``publish_raw``, which ``Publisher.publish(bytes)`` ends in; ``pub.publish`` where the
    handle has none. For the loop's critical messages, from the thread that owns ``pub``."""
    raw = getattr(pub.handle, "publish_raw", None)
    return raw if callable(raw) else pub.publish


def take_waiting(sub, raw: bool = True) -> list:
    """Every message waiting in the subscription ``sub``, oldest first: (CDR bytes, message
    info) pairs (``raw``; else the message objects); the info's ``received_timestamp`` and
    ``source_timestamp`` [ns, epoch] are when DDS received and sent it."""
    out = []
    with sub.handle:
        take = sub.handle.take_message
        while (m := take(sub.msg_type, raw)) is not None:
            out.append(m)
    return out


class MessageWait:
    """Block until a message waits in one subscription (of any node, spun or not), e.g.
    one on an :func:`unspun_node` whose message is due now: ``wait(timeout)`` [s] is True
    once one waits, False when ``timeout`` passed first. Nothing is taken."""

    def __init__(self, sub, context):
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        self._sub = sub
        with context.handle:
            self._ws = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, context.handle)

    def wait(self, timeout: float) -> bool:
        ws, handle = self._ws, self._sub.handle
        with handle:
            ws.clear_entities()
            ws.add_subscription(handle)
            ws.wait(max(0, int(timeout * 1e9)))
            return bool(ws.is_ready("subscription", 0))


def next_period(due: float, dt: float, now: float) -> float:
    """When the period after the one that began at ``due`` begins, on the ``dt`` grid, as an
    rcl timer schedules it: ``due + dt``, or, when that has passed already (whole periods
    lost), the first grid time after ``now``."""
    nxt = due + dt
    if nxt <= now:
        nxt += (math.floor((now - nxt) / dt) + 1) * dt
    return nxt


def sleep_until(t: float) -> None:
    """Sleep to ``time.monotonic() == t`` (at once when it has passed)."""
    left = t - time.monotonic()
    if left > 0:
        time.sleep(left)


def _never_called(_data) -> None:
    """The callback of a subscription on an :func:`unspun_node`."""


def unspun_subscription(node, msg_type, topic: str, qos):
    """A raw subscription of ``topic`` (resolved) on ``node`` (an :func:`unspun_node`)."""
    return node.create_subscription(msg_type, topic, _never_called, qos, raw=True)


def freeze_heap() -> None:
    """Collect once and move every object then alive out of the collector's reach
    (``gc.freeze``), as a node starts to spin: its full collections then scan only what
    the run creates. One full pass over the ~57,000 objects a six-joint plant holds after
    its start took 27 ms here: a 22 ms gap, 22 missed periods, when it fell in a 1 kHz run.
    What the start-up made lives as long as the node anyway."""
    gc.collect()
    gc.freeze()


def log_info_fast(logger, text: str) -> None:
    """``logger.info(text)``, the same line, without rclpy's look-up of the caller: that
    reads the caller's source through ``inspect`` and cost 0.6 ms a line here (8 us this
    way), a missed period when a 1 kHz plant logs its progress. The caller shows as
    ``log_info_fast`` (only a console format with ``{function_name}`` prints it). Falls
    back to ``logger.info`` where rclpy's internals differ."""
    try:
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        from rclpy.logging import LoggingSeverity
        if logger.is_enabled_for(LoggingSeverity.INFO):
            _rclpy.rclpy_logging_rcutils_log(LoggingSeverity.INFO, logger.name, text,
                                             "log_info_fast", __file__, 0)
    except (ImportError, AttributeError, TypeError):
        logger.info(text)


def apply_thread_priority(priority: int) -> dict:
    """Put every thread of this process (the executor's and the middleware's) under
    ``SCHED_FIFO`` at ``priority`` (1-99); 0 leaves the scheduling alone. Threads made
    later inherit it. Returns ``{"requested", "applied", "detail"}`` for the log and the
    run report; a refusal (no privilege) is reported, not raised, as ros2_control does."""
    if priority <= 0:
        return {"requested": 0, "applied": False, "detail": "normal scheduling"}
    try:
        tids = [int(t) for t in os.listdir("/proc/self/task")]
        for tid in tids:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as err:
        return {"requested": priority, "applied": False,
                "detail": f"could not enable SCHED_FIFO at priority {priority} ({err}): "
                          "running with normal scheduling"}
    return {"requested": priority, "applied": True,
            "detail": f"SCHED_FIFO at priority {priority} ({len(tids)} threads)"}


def spin_until_done(executor, done, context=None, period: float = 0.1) -> None:
    """Spin until the future ``done`` completes or the context shuts down.

    Always with a finite wait: measured in these wheels, EventsExecutor's
    ``spin()`` and ``spin_until_future_complete()`` without a timeout busy-loop a
    whole core while idle and never see SIGTERM; ``spin_once(timeout_sec)`` does
    neither (2.3 s vs 0.4 s of CPU over 2 s idle, /tmp/cpu.py in the issue notes).
    """
    ok = (lambda: context.ok()) if context is not None else rclpy.ok
    while ok() and (done is None or not done.done()):
        executor.spin_once(timeout_sec=period)


def _prog() -> str:
    return os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else "node"


def spin_node(factory, args=None) -> int:
    """Run one node to completion and return the process exit code.

    A configuration error prints one line (``NODE: error: ...``) and returns 2; a
    run error returns 1; Ctrl-C and SIGTERM end it quietly with 0. A node that has
    ``request_stop(reason)`` (the plant) is asked to stop on the first SIGINT or
    SIGTERM, so it can finish its report; a second signal ends the process at once.
    No traceback reaches the user for errors of ours.
    """
    import signal

    from rclpy.signals import SignalHandlerOptions

    from space_docking.nodes.params import precheck_params_files

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    transport.apply()  # loopback-only unless the user chose otherwise (also under ros2 run)
    holder: list = []
    try:
        precheck_params_files(sys.argv if args is None else args)
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except ConfigError as err:
        print(f"{_prog()}: error: {err}", file=sys.stderr)
        return EXIT_CONFIG_ERROR
    except Exception as err:  # noqa: BLE001 - rcl's argument and params-file errors
        print(f"{_prog()}: error: {str(err).splitlines()[0]}", file=sys.stderr)
        return EXIT_CONFIG_ERROR

    def on_signal(signum, _frame):
        stop = getattr(holder[0], "request_stop", None) if holder else None
        if stop is None or getattr(holder[0], "_stop_reason", None) is not None:
            # ending now: a further signal (SIGINT then SIGTERM from a launcher) must not
            # interrupt the clean-up below with a KeyboardInterrupt traceback
            # (a Python no-op, not SIG_IGN: a signal already pending when the handler became
            # SIG_IGN is reported by Python as "ignored due to race condition")
            for other in (signal.SIGINT, signal.SIGTERM):
                signal.signal(other, lambda *_: None)
            raise KeyboardInterrupt
        stop(signal.Signals(signum).name)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    try:
        holder.append(factory())
        node = holder[0]
        executor = make_executor()
        executor.add_node(node)
        done = getattr(node, "done", None)
        freeze_heap()
        own_loop = getattr(node, "spin_loop", None)  # e.g. the real-time plant's periods
        if own_loop is not None:
            own_loop(executor, done, rclpy.ok)
        else:
            spin_until_done(executor, done)
        if done is not None and done.done():
            return int(done.result() or 0)
        return EXIT_OK
    except ConfigError as err:
        print(f"{_prog()}: error: {err}", file=sys.stderr)
        return EXIT_CONFIG_ERROR
    except SpaceDockingError as err:
        print(f"{_prog()}: error: {err}", file=sys.stderr)
        return EXIT_RUN_ERROR
    except (KeyboardInterrupt, ExternalShutdownException):
        return EXIT_OK
    finally:
        for node in holder:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001 - context may be gone already
                pass
        rclpy.try_shutdown()
