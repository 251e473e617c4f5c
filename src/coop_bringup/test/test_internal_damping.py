"""The internal filter's default damping holds on a heavy object where seed 001's gains oscillate.

A generated cell (``coop-experiment generate --seed 9101 --robots 2 6 --mass 0.5 12``: 2 Pandas, a
board, the calibration errors drawn) with its board made 5 kg, internal case, in the in-process
twin (lockstep, deterministic). The grasp stiffness the internal filter pushes against grows with
the carried inertia (MuJoCo's weld), and with seed 001's D_i = 80 N s/m the filter against it
closes an oscillating loop (4-5 Hz, its wrench swinging by +-10 N within 2 s of the motion's
start); the node's default D_i (3x: ``coop_admittance.admittance.DEFAULT_D_I``, its stability
bound in the docstring) keeps the same estimate within a few tenths of a newton. Both runs end
with every arm OK.
"""

from __future__ import annotations

import numpy as np
import yaml

from coop_admittance.admittance import DEFAULT_D_I, SEED001_D_I

MASS_KG = 5.0
DURATION_S = 4.0           # 2 s still, then 2 s of the arc
WINDOW_S = (3.0, 4.0)      # where seed 001's gains have built the oscillation


def _internal_run(tmp_path, controller: dict) -> tuple[np.ndarray, tuple[str, ...]]:
    from coop_bringup.generate import GeneratorSpec, generate, write_set
    from coop_bringup.inprocess import simulate
    from coop_bringup.scenario import load_scenario

    (path,) = write_set([generate(9101, GeneratorSpec(robots=(2, 6), mass_kg=(0.5, 12.0)))], tmp_path / "gen")
    data = yaml.safe_load(path.read_text())
    assert len(data["scene"]["robots"]) == 2 and data["scene"]["object"]["shape"] == "box"
    data["scene"]["object"]["mass"] = MASS_KG
    data["controller"] = controller
    heavy = tmp_path / f"heavy_{len(controller)}.yaml"
    heavy.write_text(yaml.safe_dump(data))
    run = simulate(load_scenario(heavy), "internal", DURATION_S)
    t = run.t_ns * 1e-9
    window = (t >= WINDOW_S[0]) & (t < WINDOW_S[1])
    return run.h_int_est[:, window, :3].std(axis=1).max(axis=1), run.codes  # (N,) [N]: the swing per robot


def test_the_default_damping_holds_where_seed_001s_oscillates(tmp_path) -> None:
    assert DEFAULT_D_I == tuple(3.0 * d for d in SEED001_D_I)
    paper, paper_codes = _internal_run(tmp_path, {"internal.D": list(SEED001_D_I)})
    default, default_codes = _internal_run(tmp_path, {})
    assert paper.max() > 3.0, paper            # the oscillation (std of the internal force estimate)
    assert default.max() < 0.5, default
    assert default_codes == ("OK", "OK") and paper_codes == ("OK", "OK")
