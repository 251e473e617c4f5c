"""One run of the loop benchmark (:mod:`bench_loop`): 3 robot nodes + the bridge (+ the bag recorder),
each its own OS process over DDS, started the way ``ros2 run`` starts them; returns its statistics.

Not a benchmark itself (``make bench`` runs ``bench_*.py`` only): :func:`run` is shared by the
lockstep, realtime, recorder and pinned runs of :mod:`bench_loop`.

CPU accounting: ``/proc/<pid>/task/*/stat`` (utime + stime of every thread: the Python thread and
the middleware's) sampled every 50 ms; the CPU per control cycle is taken inside the bridge's
stepping window only (start-up and shut-down excluded), divided by the bridge steps in the window.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml


def _cpu_s(usage: Any) -> float:
    return float(usage.ru_utime + usage.ru_stime)


def _pin(cpus: set[int] | None):
    """``preexec_fn`` that pins the child (and every thread it will create) to ``cpus``."""
    if cpus is None:
        return None
    return lambda: os.sched_setaffinity(0, cpus)


def run(scenario: Any, case: str, mode: str, sim_s: float, factor: float, tmp: Path, env: dict[str, str],
        timeout_s: float, recorder: bool = False, affinity: dict[str, set[int]] | None = None,
        tag: str | None = None, profile: str | None = None, thread_priority: int = 0,
        echo: bool = False) -> dict[str, Any]:
    """One run of the bridge and every robot node (and the recorder if ``recorder``).

    Args:
        affinity: {process name ("robot_0", "bridge", "recorder"): CPU set} pins those processes
            (all their threads) from their start; the others are not pinned.
        tag: the run's directory name under ``tmp`` (default ``<mode>_<factor>``).
        profile: a file for robot 0's cProfile statistics (it then runs under ``python -m cProfile``,
            which costs it time: for finding where the time goes, not for the figures).
        thread_priority: the robot nodes' and the bridge's ``thread_priority`` (SCHED_FIFO of their
            control threads; 0: the normal scheduler).
        echo: start :mod:`echo_node` (the robot node's messages, no controller) in place of every
            robot node, with the same parameter file: the middleware floor.
    """
    from coop_bringup.ros2_run import command
    from coop_bringup.scenario import ros_params_file
    from coop_bringup.trial.plan import recorded_topics

    affinity = affinity or {}
    d = tmp / (tag or f"{mode}_{factor:g}")
    d.mkdir(parents=True, exist_ok=True)
    scene = d / "scene.yaml"
    scene.write_text(yaml.safe_dump({"scene": scenario.scene_data}))
    procs: dict[str, subprocess.Popen] = {}
    logs = {}

    def start(name: str, argv: list[str]) -> None:
        logs[name] = open(d / f"{name}.log", "w")
        procs[name] = subprocess.Popen(argv, stdout=logs[name], stderr=subprocess.STDOUT, env=env,
                                       preexec_fn=_pin(affinity.get(name)))

    try:
        if recorder:  # as coop_bringup.trial.plan.prepare starts it
            rec = {"output": str(d / "bag"), "topics": recorded_topics(scenario),
                   "queue_depth": scenario.recording_option("queue_depth"),
                   "chunk_interval": float(scenario.recording_option("chunk_interval_s")), "publish_time": "header"}
            rf = d / "recorder.yaml"
            rf.write_text(ros_params_file("bag_recorder", rec))
            start("recorder", command("coop_bringup", "bag_recorder", ["--ros-args", "--params-file", str(rf)]))
        for k in range(scenario.n_robots):
            params = scenario.robot_parameters(k, case, mode=mode)
            params["stats_file"] = str(d / f"robot_{k}.json")
            params["thread_priority"] = thread_priority
            pf = d / f"robot_{k}.yaml"
            pf.write_text(ros_params_file(f"/robot_{k}/controller", params))
            ros_args = ["--ros-args", "-r", f"__ns:=/robot_{k}", "--params-file", str(pf)]
            argv = ([sys.executable, str(Path(__file__).with_name("echo_node.py"))] + ros_args if echo
                    else command("coop_admittance", "robot_node", ros_args))
            if profile and k == 0:
                argv = [sys.executable, "-m", "cProfile", "-o", str(profile)] + argv
            start(f"robot_{k}", argv)
        bridge = scenario.bridge_parameters(scene, mode=mode, duration_s=sim_s, stats_file=str(d / "bridge.json"),
                                            realtime_factor=factor, start_timeout_s=60.0)
        bridge["thread_priority"] = thread_priority
        if recorder:
            bridge["start_recorders"] = 1  # the first step waits for the recorder (as the experiment does)
        bf = d / "bridge.yaml"
        bf.write_text(ros_params_file("bridge", bridge))
        start("bridge", command("coop_sim_bridge", "bridge_node",
                                ["--ros-args", "-r", "__node:=bridge", "--params-file", str(bf)]))
        rc: dict[str, int] = {}
        cpu: dict[str, float] = {}
        deadline = time.monotonic() + timeout_s
        samples: list[tuple[float, dict[str, float]]] = []
        pid, status, usage = _wait(procs["bridge"], deadline, lambda: samples.append(_cpu_now(procs)))
        t_exit = time.monotonic()
        rc["bridge"], cpu["bridge"] = status, _cpu_s(usage)
        for order, sig in ((("robot_",), signal.SIGINT), (("recorder",), signal.SIGTERM)):
            stopping = [n for n in procs if n.startswith(order)]
            for name in stopping:
                procs[name].send_signal(sig)
            for name in stopping:
                _, status, usage = _wait(procs[name], time.monotonic() + 30.0)
                rc[name], cpu[name] = status, _cpu_s(usage)
    finally:
        for p in procs.values():
            if p.poll() is None and p.returncode is None:
                p.kill()
                try:
                    p.wait(timeout=10)
                except (subprocess.TimeoutExpired, ChildProcessError):
                    pass
        for f in logs.values():
            f.close()
    out = _statistics(scenario, d, mode, sim_s, factor, rc, cpu, samples, t_exit, affinity)
    out["thread_priority"] = thread_priority
    if thread_priority:  # whether each process could use SCHED_FIFO (its log line)
        out["thread_priority_applied"] = {name: "on SCHED_FIFO priority" in (d / f"{name}.log").read_text()
                                          for name in procs if name != "recorder"}
    return out


def _statistics(scenario: Any, d: Path, mode: str, sim_s: float, factor: float, rc: dict[str, int],
                cpu: dict[str, float], samples: list, t_exit: float, affinity: dict) -> dict[str, Any]:
    stats = json.loads((d / "bridge.json").read_text())
    robots = [json.loads((d / f"robot_{k}.json").read_text()) for k in range(scenario.n_robots)]
    steps = max(int(stats["steps"]), 1)
    arms = stats["arms"]
    missed = [int(a["missed_commands"]) for a in arms]
    rejected = [int(a["rejected_commands"]) for a in arms]
    # a cycle is on time when its command was accepted by the bridge: every command the node sent
    # is either accepted or rejected (late = stale sequence number); the bridge's missed counter
    # alone stops counting once an arm is in an error state
    sent = [int(r["ticks"]) - int(r["counters"]["unanswered_samples"]) for r in robots]
    accepted = [max(0, s - j) for s, j in zip(sent, rejected)]
    wall = float(stats["wall_time_s"])
    out = {"mode": mode, "realtime_factor_requested": factor, "sim_s": sim_s, "exit_codes": rc,
           "affinity": {k: sorted(v) for k, v in affinity.items()},
           "bridge": {k: stats[k] for k in ("steps", "sim_time_s", "wall_time_s", "realtime_factor",
                                            "lockstep_timeouts", "pacing")},
           "missed_commands": missed, "rejected_commands": rejected, "commands_sent": sent,
           "arm_codes": [a["code"] for a in arms], "arm_texts": [a["text"] for a in arms],
           "on_time_fraction_bridge": [a / steps for a in accepted],
           "effective_rate_hz_bridge": [a / wall for a in accepted],
           # the node's view: samples answered before the next sample had arrived (a lower bound of
           # lateness; independent of the arm's state, unlike the bridge's view after a fault)
           "on_time_fraction": [max(0, int(r["ticks"]) - int(r["counters"]["late_commands"])) / steps for r in robots],
           "effective_rate_hz": [max(0, int(r["ticks"]) - int(r["counters"]["late_commands"])) / wall for r in robots],
           "robots": [{k: r.get(k) for k in ("ticks", "tick_rate_hz", "state", "counters", "controller", "invalid",
                                            "sync_dropped", "loops", "messages_taken", "response_within_period")}
                      for r in robots],
           "robot_stage_us": [r["stage_us"] for r in robots],
           "stage_us": _mean_stages([r["stage_us"] for r in robots]),
           "cpu_s": cpu,
           "cpu_us_per_cycle": {name: 1e6 * c / steps for name, c in cpu.items()},
           "log_dir": str(d)}
    out["cpu_us_per_cycle"]["total"] = sum(v for k, v in out["cpu_us_per_cycle"].items())
    out["cpu_us_per_cycle"]["capacity"] = (os.cpu_count() or 1) * 1e6 * wall / steps
    # CPU while the bridge stepped (start-up excluded): /proc samples inside its run window
    window = [(t, c) for t, c in samples if t_exit - wall + 0.2 <= t <= t_exit - 0.1]
    if len(window) >= 2:
        (ta, ca), (tb, cb) = window[0], window[-1]
        cycles = steps * (tb - ta) / wall
        loop = {name: 1e6 * (cb[name] - ca[name]) / cycles for name in ca if name in cb}
        loop["total"] = sum(v for k, v in loop.items() if "/" not in k)
        loop["capacity"] = (os.cpu_count() or 1) * 1e6 * (tb - ta) / cycles
        loop["cores_busy"] = loop["total"] / (1e6 * (tb - ta) / cycles)
        out["cpu_us_per_cycle_running"] = loop
    return out


def node_cpu_over_tick(r: dict[str, Any], tick_cpu_us: float) -> dict[str, Any]:
    """Per robot: its process's CPU per control cycle (all threads, stepping window) over the
    controller tick measured alone in the same benchmark run (``tick_cpu_us``: CPU time of one tick
    of robot 0, :func:`bench_loop.tick_alone`); beside it, the ratio over the node's own in-run tick
    (median wall time of its ``tick`` stage, preemptions included); the worst robot."""
    cpu = r.get("cpu_us_per_cycle_running") or {}
    per = {}
    for k, st in enumerate(r["robot_stage_us"]):
        name = f"robot_{k}"
        if name in cpu:
            in_run = st.get("tick", {}).get("median")
            per[name] = {"cpu_us_per_cycle": cpu[name], "python_thread_us_per_cycle": cpu.get(name + "/main"),
                         "ratio": cpu[name] / tick_cpu_us, "in_run_tick_wall_us": in_run,
                         "ratio_to_in_run_tick": cpu[name] / in_run if in_run else None}
    worst = max(per, key=lambda n: per[n]["ratio"]) if per else None
    return {"per_robot": per, "worst_robot": worst, "tick_alone_cpu_us": tick_cpu_us,
            "ratio": per[worst]["ratio"] if worst else None,
            "worst_cpu_us_per_cycle": max((p["cpu_us_per_cycle"] for p in per.values()), default=None)}


def holds(r: dict[str, Any], fraction: float) -> bool:
    """A realtime run holds: every node ended, the worst arm's commands on time >= ``fraction``,
    and no arm stopped (every arm code OK)."""
    return (all(c == 0 for c in r["exit_codes"].values()) and min(r["on_time_fraction"]) >= fraction
            and all(c == "OK" for c in r["arm_codes"]))


def _cpu_now(procs: dict[str, subprocess.Popen]) -> tuple[float, dict[str, float]]:
    """(monotonic time, {process: CPU seconds so far, process + "/main": its Python thread's share})
    from /proc/<pid>/task/<tid>/stat (utime + stime); the other threads are the middleware's
    (Fast DDS receive/event threads, rcl)."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for name, p in procs.items():
        total = main = 0.0
        try:
            for task in Path(f"/proc/{p.pid}/task").iterdir():
                fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
                cpu = (int(fields[11]) + int(fields[12])) / tick
                total += cpu
                if task.name == str(p.pid):
                    main = cpu
        except (OSError, IndexError, ValueError):
            continue
        out[name], out[name + "/main"] = total, main
    return time.monotonic(), out


def _wait(p: subprocess.Popen, deadline: float, poll: Any = None) -> tuple[int, int, Any]:
    """os.wait4 on the child (its exit status and resource usage) before ``deadline``; kills it after.
    ``poll()`` is called every 50 ms while waiting."""
    while True:
        if poll is not None:
            poll()
        pid, status, usage = os.wait4(p.pid, os.WNOHANG)
        if pid == p.pid:
            p.returncode = os.waitstatus_to_exitcode(status)
            return pid, p.returncode, usage
        if time.monotonic() > deadline:
            p.kill()
            pid, status, usage = os.wait4(p.pid, 0)
            p.returncode = os.waitstatus_to_exitcode(status)
            return pid, p.returncode, usage
        time.sleep(0.05)


def _mean_stages(per_robot: list[dict[str, dict[str, float]]]) -> dict[str, dict[str, float]]:
    names = per_robot[0].keys() if per_robot else ()
    return {n: {s: float(np.mean([r[n][s] for r in per_robot])) for s in ("median", "p99", "mean")} for n in names}
