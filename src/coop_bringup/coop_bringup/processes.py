"""Supervision of an experiment's OS processes (what ``ros2 launch`` would do, without launch).

Every child

* is started from the orchestrator's main thread with ``start_new_session=True``: it leads its own
  process group and session, so a Ctrl-C typed in the terminal reaches only the orchestrator, which
  then stops the children in order (below) instead of all of them at once;
* gets a Linux parent-death signal (``prctl(PR_SET_PDEATHSIG)``, set between fork and exec), so it
  is signalled by the kernel if the orchestrator dies without cleaning up (SIGKILL, OOM kill).
  The setting survives ``execve`` of ordinary binaries, hence also the venv's re-exec at start-up;
  it is bound to the thread that forked, which is why children are only started from the main thread;
* carries the marker ``COOP_RUN_MARKER=<run id>`` in its environment (tests look for leftovers by it
  in ``/proc/*/environ``) and writes stdout and stderr into ``<log_dir>/<name>.log`` (unbuffered
  Python, no colours; ROS' own log files go to ``<log_dir>/ros``).

Stopping (:meth:`Supervisor.stop`): children are stopped in groups of increasing ``stop_order``
(the nodes first, the recorder last so that it closes the bag after the last message). A group is
sent SIGINT, then SIGTERM after ``grace_int_s``, then SIGKILL after ``grace_term_s`` more; the
signal goes to the child's whole process group. :meth:`Supervisor.check` raises
:class:`ChildFailed` (naming the child, its exit status and the last lines of its log) for a child
that exited although it was not allowed to.
"""

from __future__ import annotations

import ctypes
import os
import shlex
import signal
import subprocess
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

from coop_estimator.errors import ConfigurationError, CoopError

#: environment variable that marks every process of one run
MARKER_ENV = "COOP_RUN_MARKER"
_PR_SET_PDEATHSIG = 1
_LIBC = ctypes.CDLL(None, use_errno=True)
_PRCTL = _LIBC.prctl
_PRCTL.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
_PRCTL.restype = ctypes.c_int


class ChildFailed(CoopError):
    """A supervised child exited when it should not have (or did not stop when asked).

    Attributes:
        name: the child's name; returncode: its exit status (negative: killed by that signal);
        tail: its last log lines.
    """

    def __init__(self, name: str, returncode: int | None, tail: Sequence[str], what: str = "exited") -> None:
        self.name = name
        self.returncode = returncode
        self.tail = list(tail)
        status = describe_returncode(returncode)
        text = "\n".join(f"    {line}" for line in self.tail) or "    (empty log)"
        super().__init__(f"{name} {what} ({status}); last log lines:\n{text}")


def describe_returncode(code: int | None) -> str:
    """``exit code 1`` / ``killed by SIGKILL`` / ``still running``."""
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


@dataclass(frozen=True)
class ChildSpec:
    """One process to supervise.

    Attributes:
        name: unique name (log file ``<name>.log``), e.g. ``robot_1``.
        argv: the command (e.g. from :func:`coop_bringup.ros2_run.command`).
        stop_order: stop group; lower groups are stopped first.
        may_finish: the child may exit by itself with status 0 (e.g. the bridge at ``duration_s``);
            any other exit before :meth:`Supervisor.stop` is a failure.
        death_signal: signal the kernel sends the child when the orchestrator dies.
    """

    name: str
    argv: tuple[str, ...]
    stop_order: int = 0
    may_finish: bool = False
    death_signal: int = signal.SIGKILL

    def __post_init__(self) -> None:
        if not self.name or "/" in self.name or self.name.startswith("."):
            raise ConfigurationError("name", self.name, "a non-empty file-name-safe child name")
        if not self.argv:
            raise ConfigurationError(f"{self.name}.argv", self.argv, "a non-empty command")
        object.__setattr__(self, "argv", tuple(str(a) for a in self.argv))


@dataclass
class Child:
    """A started child: its spec, Popen, log path and start time (monotonic [s])."""

    spec: ChildSpec
    popen: subprocess.Popen
    log_path: Path
    started: float
    stopping: bool = False
    finished_at: float | None = None

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def pid(self) -> int:
        return self.popen.pid

    def poll(self) -> int | None:
        code = self.popen.poll()
        if code is not None and self.finished_at is None:
            self.finished_at = time.monotonic()
        return code


def tail_lines(path: Path, n: int = 15) -> list[str]:
    """The last ``n`` lines of a text file (empty list if it does not exist)."""
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as f:
            return [line.rstrip("\n") for line in deque(f, maxlen=n)]
    except OSError:
        return []


def _preexec(death_signal: int, parent: int) -> Callable[[], None]:
    """The function run in the child between fork and exec (async-signal-safe enough: one prctl)."""
    def run() -> None:
        _PRCTL(_PR_SET_PDEATHSIG, death_signal, 0, 0, 0)
        if os.getppid() != parent:  # the orchestrator died before prctl took effect
            os._exit(1)
    return run


@dataclass
class Supervisor:
    """Starts, watches and stops the children of one run (module docstring).

    Args:
        log_dir: directory of the children's logs (created).
        env: base environment of the children (the ROS domain etc.); the marker is added.
        marker: value of ``COOP_RUN_MARKER`` for this run.
        grace_int_s, grace_term_s: [s] waits after SIGINT and after SIGTERM.
    """

    log_dir: Path
    env: Mapping[str, str]
    marker: str
    grace_int_s: float = 10.0
    grace_term_s: float = 5.0
    children: dict[str, Child] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.log_dir = Path(self.log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        (self.log_dir / "ros").mkdir(exist_ok=True)

    def child_env(self) -> dict[str, str]:
        env = dict(self.env)
        env[MARKER_ENV] = self.marker
        env["PYTHONUNBUFFERED"] = "1"
        env["RCUTILS_COLORIZED_OUTPUT"] = "0"
        env["ROS_LOG_DIR"] = str(self.log_dir / "ros")
        return env

    def start(self, spec: ChildSpec) -> Child:
        """Start ``spec`` (module docstring). Raises ConfigurationError for a duplicate name."""
        if spec.name in self.children:
            raise ConfigurationError("name", spec.name, "a child name not used yet in this run")
        log_path = self.log_dir / f"{spec.name}.log"
        with open(log_path, "ab") as log:
            log.write(("# " + shlex.join(spec.argv).replace("\n", "\\n") + "\n").encode())  # one header line
            log.flush()
            popen = subprocess.Popen(list(spec.argv), stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                     env=self.child_env(), start_new_session=True,
                                     preexec_fn=_preexec(int(spec.death_signal), os.getpid()))
        child = Child(spec, popen, log_path, time.monotonic())
        self.children[spec.name] = child
        return child

    def check(self) -> list[str]:
        """Names of the children that finished as allowed (``may_finish`` and status 0).

        Raises:
            ChildFailed: a child exited that was not allowed to, or exited with a non-zero status.
        """
        finished = []
        for child in self.children.values():
            code = child.poll()
            if code is None or child.stopping:
                continue
            if code == 0 and child.spec.may_finish:
                finished.append(child.name)
                continue
            raise ChildFailed(child.name, code, tail_lines(child.log_path))
        return finished

    def running(self) -> list[Child]:
        return [c for c in self.children.values() if c.poll() is None]

    def stop(self, names: Sequence[str] | None = None, immediate: Callable[[], bool] = lambda: False
             ) -> dict[str, int]:
        """Stop the children (all, or ``names``) group by group; returns every child's exit status.

        Args:
            immediate: polled while waiting; once true the graces are skipped (a second Ctrl-C).
        """
        chosen = [c for c in self.children.values() if names is None or c.name in names]
        for order in sorted({c.spec.stop_order for c in chosen}):
            group = [c for c in chosen if c.spec.stop_order == order]
            self._stop_group(group, immediate)
        return {c.name: c.poll() for c in chosen}  # type: ignore[misc]

    def _stop_group(self, group: list[Child], immediate: Callable[[], bool]) -> None:
        for c in group:
            c.stopping = True
        for sig, grace in ((signal.SIGINT, self.grace_int_s), (signal.SIGTERM, self.grace_term_s),
                           (signal.SIGKILL, 10.0)):
            alive = [c for c in group if c.poll() is None]
            if not alive:
                break
            for c in alive:
                _signal_group(c, sig)
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and any(c.poll() is None for c in alive):
                if sig != signal.SIGKILL and immediate():
                    break
                time.sleep(0.02)
        for c in group:
            try:
                c.popen.wait(timeout=5.0)
            except subprocess.TimeoutExpired:  # pragma: no cover - unkillable (D state)
                pass
            self._sweep(c)

    def _sweep(self, child: Child) -> None:
        """SIGKILL what is left of an exited child's process group (grandchildren), found by the
        run's marker and the group id, so that a recycled pid of a stranger is never hit."""
        killed = []
        for pid in pids_with_marker(self.marker):
            try:
                if os.getpgid(pid) == child.pid:
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
            except (ProcessLookupError, PermissionError):
                continue
        deadline = time.monotonic() + 5.0  # SIGKILL is asynchronous: return once they are gone
        while killed and time.monotonic() < deadline:
            alive = set(pids_with_marker(self.marker))
            killed = [pid for pid in killed if pid in alive]
            if killed:
                time.sleep(0.01)

    def kill_all(self) -> None:
        """SIGKILL every child's process group at once (last resort)."""
        for c in self.children.values():
            c.stopping = True
            if c.poll() is None:
                _signal_group(c, signal.SIGKILL)
        for c in self.children.values():
            try:
                c.popen.wait(timeout=5.0)
            except subprocess.TimeoutExpired:  # pragma: no cover
                pass
            self._sweep(c)


def _signal_group(child: Child, sig: int) -> None:
    """Send ``sig`` to the child's process group (its pgid is its pid: start_new_session).
    Only called while the child is not reaped, so its pid (= the group id) is still its own."""
    try:
        os.killpg(child.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def pids_with_marker(marker: str) -> list[int]:
    """Pids of the live processes whose environment holds ``COOP_RUN_MARKER=<marker>`` (Linux /proc)."""
    needle = f"{MARKER_ENV}={marker}".encode()
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as f:
                env = f.read().split(b"\0")
            with open(f"/proc/{entry}/stat", "rb") as f:
                state = f.read().rsplit(b")", 1)[1].split()[0]
        except OSError:
            continue
        if needle in env and state != b"Z":
            found.append(int(entry))
    return found
