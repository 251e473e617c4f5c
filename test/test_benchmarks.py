"""`make bench` keeps working: every benchmark runs at a tiny size and writes its JSON with the
keys the README and docs/performance.md quote (no speed is asserted here: the targets live in the
benchmarks' own output, `reached` true or false).

Found missing: after the start-up parameters of issue 17 became the robot node's defaults,
bench_core's controller (warm-up 0) was refused at construction and `make bench` stopped there.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

WS = Path(__file__).resolve().parents[1]

ISSUE_14_KEYS = ("node_cpu_over_tick", "node_cpu_us_per_cycle", "bridge_step_over_mj_step",
                 "lockstep_realtime_factor_with_recorder", "pinned_node_on_time_fraction",
                 "realtime_on_time_fraction", "realtime_highest_factor_20s")


def _bench(name: str, out: Path, *args: str) -> dict:
    done = subprocess.run([sys.executable, str(WS / "benchmarks" / f"bench_{name}.py"), "--out", str(out), *args],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    return json.loads((out / f"{name}.json").read_text())


def test_in_process_benchmarks_run_and_write_their_keys(tmp_path):
    core = _bench("core", tmp_path, "--ticks", "20", "--repeats", "1", "--stage-reps", "20")
    assert core["per_cycle_us"] and all(v > 0 for v in core["per_cycle_us"].values())
    assert "stage_in_tick_us" in core and "target_us" in core
    bridge = _bench("bridge", tmp_path, "--steps", "50", "--repeats", "1", "--skip-node")
    assert bridge["step_us"] > 0 and "bridge_step_over_mj_step" in bridge
    visuals = _bench("visuals", tmp_path, "--repeats", "1", "--calls", "10")
    assert all(v > 0 for v in visuals["per_cycle_us"].values()) and isinstance(visuals["reached"], bool)


@pytest.mark.integration
def test_the_loop_benchmark_runs_its_lockstep_part(tmp_path):
    """bench_loop with real node processes, lockstep and the floor only (1.5 s each: the CPU figures
    come from /proc samples 50 ms apart in 10 ms clock ticks, inside the bridge's stepping window
    less 0.3 s, and a 0.3 s run of echo nodes at ~1x real time left a window too short for one
    tick: CI measured 0 there): the issue-14 keys are all there, each with its target; those of
    the parts not run are null values, not reached. The floor's echo nodes answer every sample of
    the bridge (its arms stay OK)."""
    loop = _bench("loop", tmp_path, "--only", "lockstep", "floor", "--lockstep-s", "1.5", "--tick-reps", "20",
                  "--bridge-steps", "50")
    for key in ISSUE_14_KEYS:
        entry = loop[key]
        assert set(entry) >= {"value", "target", "target_is", "reached"}, (key, entry)
        assert isinstance(entry["reached"], bool)
    assert loop["node_cpu_over_tick"]["value"] > 0 and loop["bridge_step_over_mj_step"]["value"] > 0
    assert loop["realtime_on_time_fraction"]["value"] is None and not loop["realtime_on_time_fraction"]["reached"]
    floor, run = loop["node_floor_cpu_us_per_cycle"], loop["runs"]["lockstep_floor"]
    assert floor["value"] > 0 and set(floor["per_robot"]) == {"robot_0", "robot_1", "robot_2"}
    assert floor["robot_node_above_floor_us"] == pytest.approx(floor["robot_node_cpu_us_per_cycle"] - floor["value"])
    assert run["arm_codes"] == ["OK"] * 3 and run["missed_commands"] == [0] * 3
    assert run["commands_sent"] == [run["bridge"]["steps"]] * 3
