"""Real-time scheduling of a node's control thread (the ``thread_priority`` parameter).

A robot arm's control loop runs at a real-time priority: libfranka moves its control thread to
``SCHED_FIFO`` at the highest priority (``RealtimeConfig::kEnforce``), ros2_control's
controller_manager its update thread to ``SCHED_FIFO`` 50 (its ``thread_priority`` parameter).
With ``thread_priority`` p in [1, 99] a coop node does the same for its threads once the node is
built: the one that waits for samples, ticks and sends the commands, and the middleware's (Fast
DDS's receive threads deliver the samples: left on the normal scheduler they starve behind the
real-time threads of the other processes, measured: half of the commands of a pinned node came
late). Its threads then run as soon as a sample arrives instead of waiting for the time slice of
whatever else shares the core; Linux's real-time throttling
(``/proc/sys/kernel/sched_rt_runtime_us``, 95 % by default) leaves the rest of the machine a share.

Measured on the 2-core machine (``benchmarks/bench_loop.py``, seed 001, 3 robot nodes + bridge,
each main thread at ``SCHED_FIFO`` 50 against none): at the bridge's realtime factor 1.0, 83 % of
the commands on time instead of 33 %; factor 0.5 held for 10 s (99.6 %) instead of failing. It
needs the right to change the scheduling (root, ``CAP_SYS_NICE``, or an ``rtprio`` limit in
``/etc/security/limits.conf`` as libfranka's installation guide sets up); without it the node
warns and runs on the normal scheduler.
"""

from __future__ import annotations

import os

from coop_estimator.errors import ConfigurationError


def apply_thread_priority(priority: int, threads: str = "process") -> tuple[bool, str]:
    """Put the node's threads on ``SCHED_FIFO`` at ``priority`` (0: leave them as they are).

    Args:
        priority: 0 (the normal scheduler) or 1-99.
        threads: ``"process"``: every thread of the process now (the control thread and the
            middleware's: a sample is only as early as the middleware thread that delivers it),
            and so every thread they start later; ``"calling"``: the calling thread only.

    Returns:
        (whether the threads now run at that priority, a line for the node's log).

    Raises:
        ConfigurationError: ``priority`` outside [0, 99] or an unknown ``threads``.
    """
    p = int(priority)
    if not 0 <= p <= 99:
        raise ConfigurationError("thread_priority", priority, "0 (normal scheduling) or a SCHED_FIFO priority 1-99")
    if threads not in ("process", "calling"):
        raise ConfigurationError("threads", threads, "'process' or 'calling'")
    if p == 0:
        return False, "thread_priority 0: normal scheduling"
    if not hasattr(os, "sched_setscheduler"):  # pragma: no cover - not Linux
        return False, f"thread_priority {p} not applied: this platform has no sched_setscheduler"
    lo, hi = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
    p = min(max(p, lo), hi)
    param = os.sched_param(p)
    if threads == "calling":
        tids = [0]  # 0: the calling thread
    else:
        try:
            tids = sorted(int(t) for t in os.listdir("/proc/self/task"))
        except OSError:  # pragma: no cover - no procfs
            tids = [0]
    try:
        for tid in tids:  # Linux schedules threads: sched_setscheduler on a thread id sets that thread
            try:
                os.sched_setscheduler(tid, os.SCHED_FIFO, param)
            except ProcessLookupError:  # the thread ended meanwhile
                pass
    except PermissionError:
        return False, (f"thread_priority {p} not applied (no permission to use SCHED_FIFO: run as root, with "
                       "CAP_SYS_NICE or an rtprio limit); running on the normal scheduler")
    except OSError as exc:
        return False, f"thread_priority {p} not applied ({exc}); running on the normal scheduler"
    what = "control thread" if threads == "calling" else f"{len(tids)} threads (control and middleware)"
    return True, f"{what} on SCHED_FIFO priority {p}"


def apply_and_log(priority: int, logger: object) -> bool:
    """:func:`apply_thread_priority` for a node: the outcome goes to its rclpy ``logger`` (info,
    or a warning when refused; nothing for 0). Returns whether the priority was applied."""
    applied, text = apply_thread_priority(priority)
    if priority:
        (logger.info if applied else logger.warning)(text)  # type: ignore[attr-defined]
    return applied
