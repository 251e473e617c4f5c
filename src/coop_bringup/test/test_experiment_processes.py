"""coop_bringup.processes with small Python children (no ROS): crash naming, allowed exits, the
SIGINT -> SIGTERM -> SIGKILL escalation, stop order, parent-death signal and leftover sweep.

Every test gives its children a unique marker and checks /proc for leftovers at the end; the
children are killed in ``finally`` whatever happens."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
import uuid

import pytest

from coop_bringup.processes import ChildFailed, ChildSpec, Supervisor, describe_returncode, pids_with_marker

PY = sys.executable


def _py(code: str) -> tuple[str, ...]:
    return (PY, "-c", textwrap.dedent(code))


def _wait_for(predicate, timeout: float = 60.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _log_has(sup: Supervisor, name: str, text: str) -> bool:
    """A line of the child's output (not the command line the log starts with) contains ``text``."""
    path = sup.children[name].log_path
    return path.is_file() and any(text in line for line in path.read_text().splitlines()[1:])


@pytest.fixture
def sup(tmp_path):
    s = Supervisor(tmp_path / "logs", dict(os.environ), f"test-{uuid.uuid4().hex}", grace_int_s=2.0, grace_term_s=2.0)
    try:
        yield s
    finally:
        s.kill_all()
        assert pids_with_marker(s.marker) == []


HANDLERS = """
    import signal, sys, time
    def quit_(s, f):
        print("got", signal.Signals(s).name, flush=True); sys.exit(0)
    mode = sys.argv[1]
    if mode == "polite":
        signal.signal(signal.SIGINT, quit_)
    elif mode == "deaf_to_int":
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    else:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    print("ready", flush=True)
    time.sleep(120)
"""


def test_a_crashed_child_fails_the_run_with_its_name_and_last_log_lines(sup):
    sup.start(ChildSpec("robot_7", _py("""
        print("loading the model")
        print("boom: something broke")
        raise SystemExit(3)
    """)))
    with pytest.raises(ChildFailed) as info:
        _wait_for(lambda: bool(sup.check()) and False, what="the crash")
    exc = info.value
    assert exc.name == "robot_7" and exc.returncode == 3
    assert any("boom: something broke" in line for line in exc.tail)
    assert "robot_7 exited (exit code 3)" in str(exc) and "boom" in str(exc)


def test_a_child_killed_by_a_signal_is_named_with_the_signal(sup):
    child = sup.start(ChildSpec("bridge", _py("import time; print('up', flush=True); time.sleep(60)")))
    _wait_for(lambda: _log_has(sup, "bridge", "up"), what="start")
    os.kill(child.pid, signal.SIGKILL)
    with pytest.raises(ChildFailed) as info:
        _wait_for(lambda: bool(sup.check()) and False, what="the kill")
    assert info.value.name == "bridge" and "killed by SIGKILL" in str(info.value)


def test_a_child_that_may_finish_is_reported_not_failed(sup):
    sup.start(ChildSpec("bridge", _py("print('done')"), may_finish=True))
    sup.start(ChildSpec("robot_0", (*_py(HANDLERS), "polite")))
    _wait_for(lambda: sup.check() == ["bridge"], what="the bridge to finish")
    _wait_for(lambda: _log_has(sup, "robot_0", "ready"), what="robot_0 ready")
    assert sup.stop() == {"bridge": 0, "robot_0": 0}




def test_stop_escalates_from_sigint_to_sigterm_to_sigkill(tmp_path):
    s = Supervisor(tmp_path / "logs", dict(os.environ), f"test-{uuid.uuid4().hex}", grace_int_s=0.5, grace_term_s=0.5)
    try:
        for mode in ("polite", "deaf_to_int", "deaf"):
            s.start(ChildSpec(mode, (*_py(HANDLERS), mode)))
        for mode in ("polite", "deaf_to_int", "deaf"):
            _wait_for(lambda m=mode: _log_has(s, m, "ready"), what=f"{mode} ready")
        codes = s.stop()
        assert codes == {"polite": 0, "deaf_to_int": -signal.SIGTERM, "deaf": -signal.SIGKILL}
        assert _log_has(s, "polite", "got SIGINT")
    finally:
        s.kill_all()
        assert pids_with_marker(s.marker) == []


def test_groups_stop_in_order_the_recorder_last(sup):
    first = sup.start(ChildSpec("robot_0", (*_py(HANDLERS), "polite"), stop_order=0))
    sup.start(ChildSpec("bag_recorder", _py(f"""
        import os, signal, sys, time
        def quit_(s, f):
            try:
                os.kill({first.pid}, 0)
                alive = True
            except ProcessLookupError:
                alive = False
            print("robot_0 alive when I was stopped:", alive, flush=True)
            sys.exit(0)
        signal.signal(signal.SIGINT, quit_)
        print("ready", flush=True)
        time.sleep(120)
    """), stop_order=1))
    _wait_for(lambda: _log_has(sup, "robot_0", "ready") and _log_has(sup, "bag_recorder", "ready"), what="ready")
    codes = sup.stop()
    assert codes == {"robot_0": 0, "bag_recorder": 0}
    assert _log_has(sup, "bag_recorder", "robot_0 alive when I was stopped: False")


def test_children_die_with_a_killed_orchestrator(tmp_path):
    """PR_SET_PDEATHSIG: SIGKILL of the orchestrator (no cleanup possible) still ends its children."""
    marker = f"test-{uuid.uuid4().hex}"
    script = textwrap.dedent(f"""
        import os, sys, time
        from pathlib import Path
        from coop_bringup.processes import ChildSpec, Supervisor
        s = Supervisor(Path({str(tmp_path / 'logs')!r}), dict(os.environ), {marker!r})
        s.start(ChildSpec("robot_0", ({PY!r}, "-c", "import time; time.sleep(120)")))
        s.start(ChildSpec("bag_recorder", ({PY!r}, "-c", "import time; time.sleep(120)"), death_signal=15))
        print("started", flush=True)
        time.sleep(120)
    """)
    orchestrator = subprocess.Popen([PY, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert orchestrator.stdout.readline().strip() == "started"
        _wait_for(lambda: len(pids_with_marker(marker)) == 2, what="two children")
        orchestrator.kill()
        orchestrator.wait(timeout=30)
        _wait_for(lambda: pids_with_marker(marker) == [], timeout=30, what="the children to die")
    finally:
        if orchestrator.poll() is None:
            orchestrator.kill()
        for pid in pids_with_marker(marker):
            os.kill(pid, signal.SIGKILL)


def test_grandchildren_left_behind_are_swept(sup):
    sup.start(ChildSpec("robot_0", _py(f"""
        import subprocess, time
        subprocess.Popen([{PY!r}, "-c", "import signal, time; signal.signal(2, 1); signal.signal(15, 1); "
                          "print('grandchild', flush=True); time.sleep(120)"])
        print("ready", flush=True)
        time.sleep(120)
    """)))
    _wait_for(lambda: _log_has(sup, "robot_0", "grandchild") and len(pids_with_marker(sup.marker)) == 2,
              what="child and grandchild")
    sup.stop()
    assert pids_with_marker(sup.marker) == []


def test_describe_returncode():
    assert describe_returncode(None) == "still running"
    assert describe_returncode(0) == "exit code 0"
    assert describe_returncode(-9) == "killed by SIGKILL"


def test_child_spec_validation():
    from coop_estimator.errors import ConfigurationError
    with pytest.raises(ConfigurationError):
        ChildSpec("a/b", ("x",))
    with pytest.raises(ConfigurationError):
        ChildSpec("robot", ())
