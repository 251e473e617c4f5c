"""Loop benchmark (issues 5, 14): 3 robot nodes + the bridge, each its own OS process, over DDS.

Runs seed 001's experiment (config/experiments/panda3_board.yaml, case ``full``) in a fresh ROS
domain, every node started the way ``ros2 run`` starts it (:mod:`loop_run`):

1. lockstep for ``--lockstep-s`` of sim time, no recorder: the bridge's realtime factor, and each
   robot node's CPU per control cycle over its own controller tick;
2. the same with the bag recorder (as ``coop-experiment run`` / ``make demo`` record);
3. realtime at factor 1.0 (the Panda FCI's 1 kHz) for ``--realtime-s`` of sim time; when it does not
   hold (>= 99 % of the commands on time on the worst arm, no arm stopped), the factors of
   ``--factors`` in increasing order, each for ``--realtime-s``, until one fails: the highest that holds;
4. realtime at factor 1.0 for ``--pinned-s`` with robot 0 pinned to one core and the other
   processes (robots 1, 2, bridge) to the other (``os.sched_setaffinity`` from each process's
   start: a lab gives each robot its own computer): robot 0's commands on time;
5. the bridge's lockstep step with 3 arms in-process over the ``mj_step`` inside it (CPU time);
6. the lockstep run again with :mod:`echo_node` in place of every robot node (the robot node's
   messages, entities and receive loop, no controller): the middleware floor of a robot node's
   control cycle on this machine, and the lockstep speed of the team with a controller that costs
   nothing.

A command is on time when the node answered the sample and the next sample had not arrived when
it sent the command (its own late detection; the bridge publishes the next sample at the
command's deadline). The bridge's view (accepted = sent and not rejected as late) is in
runs[].on_time_fraction_bridge: exact while the arm is OK, meaningless after a fault.

Writes <out>/loop.json; the issue-14 keys each as {value, target, reached} plus the figures beside:

    node_cpu_over_tick                    worst robot, lockstep run: CPU (all threads) per control cycle
                                          of its process / the controller tick measured alone in this
                                          benchmark run (median CPU, tick_alone) (target <= 3; also
                                          <= 350 us absolute)
    bridge_step_over_mj_step              in-process lockstep step, 3 arms / its mj_step1 + mj_step2, CPU
                                          time of the same steps (target <= 3)
    lockstep_realtime_factor_with_recorder  sim s / wall s in lockstep with the recorder (target >= 1.0)
    pinned_node_on_time_fraction          robot 0 on its own core, realtime 1.0 (target >= 0.99)
    realtime_on_time_fraction             realtime 1.0 for --realtime-s, worst arm (target >= 0.99)
    realtime_highest_factor_20s           highest factor that holds for --realtime-s (target 1.0; 0: none)
    cpu_budget                            realtime 1.0: CPU per cycle of every process, their total and the
                                          capacity (cores x 1 ms): the proof when 2 cores cannot carry it
    node_floor_cpu_us_per_cycle           run 6: the worst echo node's CPU per control cycle (all threads), a
                                          lower bound of node_cpu_us_per_cycle; beside it the robot node's
                                          CPU above that floor and the team's lockstep factor with echo nodes

and the issue-5 figures (lockstep_realtime_factor, realtime_effective_rate_hz, stage_us, ...).

The realtime runs (3, 4) run every node's threads on SCHED_FIFO ``--thread-priority`` (default 50,
the nodes' ``thread_priority`` parameter), as a lab runs libfranka's or ros2_control's control
loops; ``--thread-priority 0`` measures them on the normal scheduler. Lockstep runs always use
the normal scheduler.

    python benchmarks/bench_loop.py --out out/bench [--lockstep-s 2] [--realtime-s 20] [--pinned-s 10]
        [--factors 0.25 0.5 0.75]

A measurement, not a test: it never fails on a slow machine; it prints what it measured. It exits
non-zero only if a node crashes or a run does not finish.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

import loop_run

WS = Path(__file__).resolve().parents[1]
SCENARIO = WS / "config" / "experiments" / "panda3_board.yaml"
ON_TIME = 0.99
TARGETS = {"lockstep_realtime_factor": 1.5, "realtime_effective_rate_hz": 1000.0, "realtime_on_time_fraction": ON_TIME}
#: issue 14: (target, "max" = at most / "min" = at least)
ISSUE14 = {"node_cpu_over_tick": (3.0, "max"), "node_cpu_us_per_cycle": (350.0, "max"),
           "bridge_step_over_mj_step": (3.0, "max"), "lockstep_realtime_factor_with_recorder": (1.0, "min"),
           "pinned_node_on_time_fraction": (ON_TIME, "min"), "realtime_on_time_fraction": (ON_TIME, "min"),
           "realtime_highest_factor_20s": (1.0, "min")}


def _key(name: str, value: float | None, **beside: Any) -> dict[str, Any]:
    target, kind = ISSUE14[name]
    reached = value is not None and (value <= target if kind == "max" else value >= target)
    return {"value": value, "target": target, "target_is": "at most" if kind == "max" else "at least",
            "reached": bool(reached), **beside}


def _print_run(r: dict[str, Any], seconds: float) -> None:
    cpu = r.get("cpu_us_per_cycle_running", r["cpu_us_per_cycle"])
    print(f"{r['tag']}: {r['bridge']['steps']} steps, arms {','.join(r['arm_codes'])}, bridge realtime factor "
          f"{r['bridge']['realtime_factor']:.3f}, on time {min(r['on_time_fraction']):.4f} (worst), "
          f"effective {np.mean(r['effective_rate_hz']):.0f} Hz, robot tick "
          f"{r['stage_us'].get('tick', {}).get('median', float('nan')):.0f} us, response "
          f"{r['stage_us'].get('response', {}).get('median', float('nan')):.0f} us, CPU/cycle "
          f"{cpu['total']:.0f} us of {cpu['capacity']:.0f} ({seconds:.0f} s)", flush=True)
    for name, code in r["exit_codes"].items():
        if code != 0:
            print(f"  {name} exited {code}; logs in {r['log_dir']}", file=sys.stderr)


def _floor(floor: dict[str, Any] | None, robots: dict[str, Any] | None) -> dict[str, Any]:
    """The echo nodes' CPU per lockstep cycle (run 6) beside the robot nodes' (run 1)."""
    note = ("lockstep run with benchmarks/echo_node.py in place of every robot node (same entities, QoS, "
            "serialized messages and receive loop; no controller): CPU per control cycle of its process, all "
            "threads; a lower bound of node_cpu_us_per_cycle on this machine")
    if floor is None:
        return {"value": None, "note": note}
    cpu = floor.get("cpu_us_per_cycle_running") or {}
    per = {n: {"cpu_us_per_cycle": cpu[n], "python_thread_us_per_cycle": cpu.get(n + "/main")}
           for n in sorted(cpu) if n.startswith("robot_") and "/" not in n}
    worst = max((p["cpu_us_per_cycle"] for p in per.values()), default=None)
    robot = None if robots is None else robots.get("worst_cpu_us_per_cycle")
    return {"value": worst, "per_robot": per, "bridge_cpu_us_per_cycle": cpu.get("bridge"),
            "lockstep_realtime_factor": floor["bridge"]["realtime_factor"],
            "robot_node_cpu_us_per_cycle": robot,
            "robot_node_above_floor_us": None if robot is None or worst is None else robot - worst,
            "target_of_node_cpu_us_per_cycle": ISSUE14["node_cpu_us_per_cycle"][0], "note": note}


def bridge_ratio(steps: int) -> dict[str, Any]:
    """:func:`bench_bridge.step_over_mj_step` (the same figure as bridge.json's)."""
    import bench_bridge

    return bench_bridge.step_over_mj_step(steps)


def tick_alone(reps: int) -> dict[str, float]:
    """Robot 0's controller tick alone in this process (:class:`bench_core.Cell`, N = 3, seed 001,
    RUNNING): median CPU time of the thread (``time.thread_time``: preemptions by the other
    processes excluded, like the nodes' /proc CPU figures) and median wall time [us]."""
    import bench_core

    cell = bench_core.Cell(3)
    for _ in range(500):
        cell.tick()
    cpu = [cell.tick(time.thread_time) for _ in range(reps)]
    wall = [cell.tick() for _ in range(reps)]
    return {"cpu_us": float(np.median(cpu)) * 1e6, "wall_us": float(np.median(wall)) * 1e6, "reps": reps}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/bench")
    ap.add_argument("--case", default="full")
    ap.add_argument("--lockstep-s", type=float, default=2.0)
    ap.add_argument("--realtime-s", type=float, default=20.0)
    ap.add_argument("--pinned-s", type=float, default=10.0)
    ap.add_argument("--factors", type=float, nargs="*", default=[0.25, 0.5, 0.75],
                    help="factors below 1.0 tried in increasing order when 1.0 does not hold")
    ap.add_argument("--bridge-steps", type=int, default=2000)
    ap.add_argument("--tick-reps", type=int, default=2000, help="ticks of the controller alone (the ratio's divisor)")
    ap.add_argument("--only", nargs="*", default=None, choices=("lockstep", "recorder", "realtime", "pinned", "floor"),
                    help="run only these parts (quick A/B comparisons; the other keys are then null)")
    ap.add_argument("--thread-priority", type=int, default=50,
                    help="thread_priority (SCHED_FIFO) of the robot nodes' and the bridge's control threads in the "
                         "realtime runs, as libfranka / ros2_control run theirs (0: the normal scheduler; lockstep "
                         "runs always use the normal one)")
    ap.add_argument("--profile-robot0", default=None,
                    help="cProfile robot 0 of the lockstep run into this file (slows it: not for the figures)")
    args = ap.parse_args()
    sys.path[:0] = [str(WS / "src" / p) for p in ("coop_estimator", "coop_admittance", "coop_sim_bridge",
                                                   "coop_bringup")]
    from coop_bringup.domain import claim_domain
    from coop_bringup.scenario import load_scenario

    scenario = load_scenario(SCENARIO)
    load_before = os.getloadavg()
    t_start = time.monotonic()
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    cpus = sorted(os.sched_getaffinity(0))
    runs: dict[str, dict[str, Any]] = {}
    with claim_domain() as claim, tempfile.TemporaryDirectory(prefix="bench_loop_") as tmp_name:
        env = claim.env()
        tmp = Path(tmp_name)

        def go(tag: str, mode: str, sim_s: float, factor: float, **kw: Any) -> dict[str, Any]:
            t0 = time.monotonic()
            timeout = 60.0 + sim_s / min(factor, 1.0) * (20.0 if mode == "lockstep" else 3.0)
            r = loop_run.run(scenario, args.case, mode, sim_s, factor, tmp, env, timeout, tag=tag, **kw)
            r["tag"] = tag
            runs[tag] = r
            _print_run(r, time.monotonic() - t0)
            return r

        parts = set(args.only or ("lockstep", "recorder", "realtime", "pinned", "floor"))
        lock = go("lockstep", "lockstep", args.lockstep_s, 1.0, profile=args.profile_robot0) if "lockstep" in parts else None
        lock_rec = go("lockstep_recorder", "lockstep", args.lockstep_s, 1.0, recorder=True) if "recorder" in parts else None
        prio = args.thread_priority
        rt1 = go("realtime_1", "realtime", args.realtime_s, 1.0, thread_priority=prio) if "realtime" in parts else None
        sweep = [rt1] if rt1 else []
        highest = None if rt1 is None else 1.0 if loop_run.holds(rt1, ON_TIME) else 0.0
        if highest == 0.0:
            for f in sorted(x for x in args.factors if x < 1.0):
                r = go(f"realtime_{f:g}", "realtime", args.realtime_s, f, thread_priority=prio)
                sweep.append(r)
                if not loop_run.holds(r, ON_TIME):
                    break
                highest = f
        pinned_aff = ({"robot_0": {cpus[0]}, **{n: {cpus[1]} for n in ("robot_1", "robot_2", "bridge")}}
                      if len(cpus) >= 2 else None)
        pinned = (go("pinned_realtime_1", "realtime", args.pinned_s, 1.0, affinity=pinned_aff, thread_priority=prio)
                  if pinned_aff and "pinned" in parts else None)
        floor = go("lockstep_floor", "lockstep", args.lockstep_s, 1.0, echo=True) if "floor" in parts else None
        failed = [(tag, n, c) for tag, r in runs.items() for n, c in r["exit_codes"].items() if c != 0]
        if failed:  # keep the logs of a failed run
            keep = out_dir / "loop_logs"
            keep.mkdir(exist_ok=True)
            for r in runs.values():
                for f in Path(r["log_dir"]).glob("*.log"):
                    (keep / f"{Path(r['log_dir']).name}_{f.name}").write_text(f.read_text())
    bridge = bridge_ratio(args.bridge_steps)
    tick = tick_alone(args.tick_reps)
    cpu_lock = loop_run.node_cpu_over_tick(lock, tick["cpu_us"]) if lock else None
    cpu_rt = loop_run.node_cpu_over_tick(rt1, tick["cpu_us"]) if rt1 else None
    budget = (rt1.get("cpu_us_per_cycle_running") or rt1["cpu_us_per_cycle"]) if rt1 else None
    floor_cpu = _floor(floor, cpu_lock)

    def get(r: dict[str, Any] | None, *path: Any) -> Any:
        for p in path:
            if r is None:
                return None
            r = r[p]
        return r

    result = {
        "node_cpu_over_tick": _key("node_cpu_over_tick", get(cpu_lock, "ratio"), run="lockstep",
                                   tick_alone=tick, robots=cpu_lock, realtime_1=cpu_rt),
        "node_cpu_us_per_cycle": _key("node_cpu_us_per_cycle", get(cpu_lock, "worst_cpu_us_per_cycle"),
                                      run="lockstep", realtime_1=get(cpu_rt, "worst_cpu_us_per_cycle")),
        "bridge_step_over_mj_step": _key("bridge_step_over_mj_step", bridge["ratio"], **bridge),
        "lockstep_realtime_factor_with_recorder": _key("lockstep_realtime_factor_with_recorder",
                                                       get(lock_rec, "bridge", "realtime_factor"),
                                                       without_recorder=get(lock, "bridge", "realtime_factor")),
        "pinned_node_on_time_fraction": _key(
            "pinned_node_on_time_fraction", get(pinned, "on_time_fraction", 0), affinity=get(pinned, "affinity"),
            bridge_view=get(pinned, "on_time_fraction_bridge", 0),
            response_within_1ms=get(pinned, "robots", 0, "response_within_period"),
            arm_codes=get(pinned, "arm_codes"), others=get(pinned, "on_time_fraction"),
            bridge_overruns=get(pinned, "bridge", "pacing", "overruns"), thread_priority=args.thread_priority,
            cpu_us_per_cycle=get(pinned, "cpu_us_per_cycle_running")),
        "realtime_on_time_fraction": _key("realtime_on_time_fraction",
                                          min(rt1["on_time_fraction"]) if rt1 else None,
                                          per_arm=get(rt1, "on_time_fraction"), arm_codes=get(rt1, "arm_codes"),
                                          bridge_view=get(rt1, "on_time_fraction_bridge"),
                                          response_within_1ms=[r["response_within_period"] for r in rt1["robots"]]
                                          if rt1 else None, thread_priority=args.thread_priority,
                                          sim_s=args.realtime_s),
        "realtime_highest_factor_20s": _key("realtime_highest_factor_20s", highest, sim_s=args.realtime_s,
                                            thread_priority=args.thread_priority,
                                            tried=[r["realtime_factor_requested"] for r in sweep]),
        "node_floor_cpu_us_per_cycle": floor_cpu,
        "cpu_budget": {"run": "realtime_1", "us_per_cycle": budget,
                       "note": "CPU of every process per 1 ms cycle, all threads (name/main: the Python thread); "
                               "total vs capacity = cores x wall time per cycle"},
        # issue 5's figures
        "lockstep_realtime_factor": get(lock, "bridge", "realtime_factor"),
        "realtime_effective_rate_hz": float(np.mean(rt1["effective_rate_hz"])) if rt1 else None,
        "realtime_arm_codes": get(rt1, "arm_codes"),
        "stage_us": get(rt1, "stage_us"),
        "stage_us_lockstep": get(lock, "stage_us"),
        "cpu_us_per_cycle": {tag: r.get("cpu_us_per_cycle_running") for tag, r in runs.items()},
        "realtime_sweep": [{"realtime_factor": r["realtime_factor_requested"],
                            "rate_hz": 1000.0 * r["realtime_factor_requested"],
                            "on_time_fraction_worst_arm": min(r["on_time_fraction"]),
                            "holds": loop_run.holds(r, ON_TIME), "arm_codes": r["arm_codes"],
                            "bridge_realtime_factor": r["bridge"]["realtime_factor"],
                            "effective_rate_hz": float(np.mean(r["effective_rate_hz"])),
                            "bridge_overruns": r["bridge"]["pacing"].get("overruns")} for r in sweep],
        "targets": TARGETS,
        "runs": runs,
        "machine": {"cpus": os.cpu_count(), "load_avg_1min_before": load_before[0],
                    "load_avg_1min_after": os.getloadavg()[0],
                    "fastrtps_profiles_file": os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", "")},
        "wall_s": round(time.monotonic() - t_start, 1),
        "command": " ".join(sys.argv),
    }
    (out_dir / "loop.json").write_text(json.dumps(result, indent=2))
    print("issue 14 targets:")
    for name in ISSUE14:
        k = result[name]
        v = k["value"]
        print(f"  {name:40s} {'-' if v is None else f'{v:.4g}':>10s}  target {k['target_is']} {k['target']:g}: "
              f"{'reached' if k['reached'] else 'NOT reached'}")
    if floor_cpu["value"] is not None:
        print(f"  node floor (echo nodes, lockstep): {floor_cpu['value']:.0f} us/cycle; robot node "
              f"{floor_cpu['robot_node_cpu_us_per_cycle'] or float('nan'):.0f} us; team with echo nodes "
              f"{floor_cpu['lockstep_realtime_factor']:.3f}x real time")
    if budget:
        print("  realtime 1.0 CPU budget [us/cycle]: " + ", ".join(
            f"{n} {v:.0f}" for n, v in budget.items() if "/" not in n and n != "cores_busy"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
