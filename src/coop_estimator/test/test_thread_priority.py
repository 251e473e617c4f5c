"""thread_priority: the calling thread, and only it, moves to SCHED_FIFO (or the node is told why not)."""

from __future__ import annotations

import os
import threading

import pytest

from coop_estimator.errors import ConfigurationError
from coop_estimator.ros.thread_priority import apply_thread_priority


def _in_thread(priority: int) -> dict:
    """Apply in a fresh thread (pytest's own stays as it is) and read back that thread's policy."""
    seen: dict = {}

    def body() -> None:
        seen["before"] = os.sched_getscheduler(0)
        seen["result"] = apply_thread_priority(priority, threads="calling")
        seen["after"] = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority

    t = threading.Thread(target=body)
    t.start()
    t.join()
    return seen


def test_zero_leaves_the_scheduler_alone() -> None:
    seen = _in_thread(0)
    assert seen["result"] == (False, "thread_priority 0: normal scheduling")
    assert seen["after"][0] == seen["before"]


def test_a_priority_is_applied_to_the_calling_thread_only_or_refused_with_a_reason() -> None:
    main_before = os.sched_getscheduler(0)
    seen = _in_thread(10)
    applied, text = seen["result"]
    if applied:
        assert seen["after"] == (os.SCHED_FIFO, 10) and "SCHED_FIFO priority 10" in text
    else:  # no permission here: the thread keeps its policy and the log line says why
        assert seen["after"][0] == seen["before"] and "not applied" in text
    assert os.sched_getscheduler(0) == main_before  # the other threads are untouched


@pytest.mark.parametrize("bad", [-1, 100])
def test_out_of_range_names_the_parameter(bad: int) -> None:
    with pytest.raises(ConfigurationError) as info:
        apply_thread_priority(bad)
    assert info.value.field == "thread_priority"


def test_process_scope_moves_every_thread_of_the_process() -> None:
    """In a child process (not pytest's own threads): the threads running when it is called, and a
    thread started afterwards (it inherits the policy), end up on SCHED_FIFO."""
    import subprocess
    import sys

    code = """
import os, threading, time
from coop_estimator.ros.thread_priority import apply_thread_priority
ev = threading.Event()
t = threading.Thread(target=ev.wait, daemon=True); t.start()
applied, text = apply_thread_priority(7)
later = {}
def probe():
    later['policy'] = os.sched_getscheduler(0)
u = threading.Thread(target=probe); u.start(); u.join()
policies = {}
for tid in os.listdir('/proc/self/task'):
    try:
        policies[int(tid)] = os.sched_getscheduler(int(tid))
    except ProcessLookupError:  # the joined probe thread may still be listed while it exits
        pass
print(applied, set(policies.values()) == {os.SCHED_FIFO}, later['policy'] == os.SCHED_FIFO, len(policies) >= 2, text)
ev.set()
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    applied, every, inherited, several, *text = out.stdout.split()
    if applied == "True":
        assert (every, inherited, several) == ("True", "True", "True") and "SCHED_FIFO priority 7" in " ".join(text)
    else:
        assert "not applied" in " ".join(text)


def test_apply_and_log_says_nothing_for_zero_and_keeps_the_range_check() -> None:
    from coop_estimator.ros.thread_priority import apply_and_log

    said: list[str] = []
    logger = type("Log", (), {"info": staticmethod(said.append), "warning": staticmethod(said.append)})()
    assert apply_and_log(0, logger) is False and said == []
    with pytest.raises(ConfigurationError):
        apply_and_log(100, logger)
