# Seed 001's experiment: three Franka Emika Panda arms carry the 90 x 45 x 0.6 cm wooden board
# (0.8 kg) along an arc of radius 0.3 m and angle pi/8 while rotating it pi/8 about z (20 s = 2 s
# still + 15 s motion + 3 s still); the board's leading edge meets a fixed vertical cylinder at
# about t = 11 s. The four case studies (positional, external, internal, full) differ only in the
# two filter switches. Admittance gains are the paper's (section VI). Schema:
# src/coop_bringup/coop_bringup/scenario.py; scene fields: docs/bridge.md; robot parameters:
# `ros2 run coop_admittance robot_node --help`.
#
# Run:     coop-experiment run config/experiments/panda3_board.yaml --case full --out out/demo
# Compare: coop-experiment compare config/experiments/panda3_board.yaml --out out/compare
#
# Tuning (issue 6). Every departure from config/scenes/panda3_board.yaml and from the defaults is
# listed here with the reason; the numbers come from the in-process lockstep twin
# (coop_bringup.inprocess, bitwise equal to a lockstep run with processes) and were re-measured
# with `coop-experiment compare`.
#
# 1. grasp_weld.solref [0.05, 1.0] (scene default 0.02): with the stiff default weld the internal
#    admittance (M_i = 15 kg against a stiff grasp, plus the observer's and CLIK's lags) is unstable:
#    internal force 170-570 N within 5 s of the internal case. 0.05 keeps it stable (1.0 N).
#    A softer grasp also stands in for the fingertips and the flexible board of the paper.
# 2. (robot bases as in the scene file.) An earlier bridge modelled the Panda joints without rotor
#    inertia: its explicitly integrated joint-loop damping (D = 80 N m s/rad on joints 1-4) was then
#    unstable near q2 = 0, where joints 1 and 3 are coaxial (largest eigenvalue of dt M^-1 D 4.3 > 2),
#    and robot 1, whose q2 crosses 0 along the arc, had to move to x = 1.15 m. With the rotor
#    inertia (0.1 kg m^2 per joint, motor side, excluded from tau_J; docs/bridge.md) the eigenvalue
#    stays below 0.8 in every posture and the scene's layout runs as is.
# 3. obstacle at (0.74, 0.623, 0.35) (scene: (0.603, 0.588, 0.35)), still touched at t = 11.0 s
#    (geometry of the desired path: first contact 11.008 s; ground truth, positional case,
#    lockstep: see the comparison). The old place hit the middle of the leading short edge
#    head-on and stayed 5.4 cm inside the board's final pose. With a weld that cannot slip (the
#    paper's board slipped between the fingertips) positional control then winds up (the FCI
#    integrates the commanded velocity while the board is blocked): 250-430 N and joint-limit
#    reflexes of all arms 2-6 s after contact, in the positional and the internal case. Here the
#    cylinder meets the leading corner, the board slides along the curved surface (as in the
#    paper: "a small residual sliding along the curved contact surface") and leaves it at ~12.8 s
#    (largest overlap of the desired board with the cylinder 6.5 mm).
# 4. obstacle contact solref [0.1, 1.0], solimp [0.0, 0.95, 0.01, 0.5, 2] (scene: [0.01, 1.0],
#    MuJoCo's default solimp): a compliant curved surface. The stiff contact starts with a force
#    step (the impedance jumps to 0.9 at zero penetration), which the momentum observers pass on
#    at up to 50 x the step per second; the consensus needs 1-2 ms per hop to relay it, so the
#    estimation error reached 8-25 % at the impact. With the impedance rising from 0 over 10 mm
#    of penetration and a 0.1 s time constant the contact force builds up over tens of ms.
# 5. team.consensus_step = 1.0, i.e. k0 = 1000 1/s on this ring with 1 ms cycles (was k0 = 500):
#    k0 * dt * in-degree = 1, the largest value of the convex consensus step (eq 11 in Euler form);
#    each hop then relays its in-neighbour's estimate of the previous instant (1 ms per hop instead
#    of ~2 ms), which halves the lag of the 2-hop estimates, the worst pair. Measured (in-process,
#    internal / full case, t >= 1 s): 6.4 % / 6.4 % at k0 = 500, 3.4 % / 2.1 % at k0 = 1000
#    (observer gain 35 with k0 = 500: 5.2 %; 25: the start-up lasts beyond 1 s). Written as the
#    step so that another graph (in-degree 2) gets the k0 that is still convex (500 1/s).
# 6. metrics.t_start_s = 1.0: the estimation and measurement errors are evaluated from 1 s on.
#    Before that the controllers start up: the observers converge (K_O = 50 1/s), the filters go
#    live at control.warmup_s = 0.25 s and the internal one relieves within ~0.2 s the ~14 N squeeze
#    that the calibration errors built meanwhile (robot 2's wrench falls to ~1.6 N while changing
#    at ~200 N/s: 28 % normalized error). Seed 001's record starts with the team already holding
#    the board in steady state. The start-up maximum is reported beside the target value
#    (estimation.startup_max_normalized_error in metrics.json).
# 7. (issue 17, docs/generalization.md) startup.ramp_s 0 and startup.bias_removal false: seed 001's
#    original start (the closed chain's reference from the first tick, no own-wrench calibration),
#    so that this file reproduces seed 001's record bit for bit. The robot node's defaults
#    (startup.ramp_s = 1 s: each arm holds its grasp during the warm-up and reaches the closed chain's
#    reference 1 s later; the bias calibration while it holds) are measured on this cell in
#    panda3_board_startup.yaml, which extends this file: the start-up transient goes (estimation
#    error from the end of the warm-up to 1 s: 0.47 -> 0.012); docs/generalization.md has the table.
#    The calibration lowers the median measurement error of robots 1 and 2 from 12 % to 2-3 %, but
#    this file's largest measurement error is the sample of the first contact (10.98 s), and with the
#    calibration that sample's ratio goes from 0.369 to 0.399 (robot 0, without calibration error,
#    from 0.6 % to 4 % median: the error of the load-share model).
# Unchanged: the paper's gains, the dead-zones (external [1 N, 0.2 N m], internal [0.5 N, 0.05 N m];
# a wider internal dead-zone, 1.5 N, did not lower the impact error and doubled the residual
# internal force), the observer gain (25 1/s did not help either), the calibration errors.
# The internal damping D_i is the paper's 80 N s/m (25 N m s/rad) here, set below; the robot node's
# default is 3x that (coop_admittance.admittance.DEFAULT_D_I): on heavier objects (generated cells
# of 2.6 kg and more) the paper's value lets the internal filter oscillate against the grasp
# (docs/generalization.md, "Heavier objects"). A scenario that extends this file with a heavier
# object should set internal.D to the node's default: this cell with a 3 kg board and the paper's
# D_i stops two arms on REFLEX at 4 s (internal forces ~280 N); with the default every arm runs
# (internal wrench within 0.7 N). On this cell as it is, the default changes the full case's
# numbers in the third digit (in-process twin, 20 s: estimation 0.0387 -> 0.0388, measurement
# 0.369 -> 0.354, internal RMS 0.718 -> 0.720 N, contact peak 2.98 -> 2.96 N, start-up 0.52 ->
# 0.14 s); it is kept at the paper's value so that this file stays seed 001's reproduction.
experiment: {name: panda3_board, description: 'seed 001: 3 Pandas, board, arc + rotation, cylinder contact', duration_s: 20.0,
  mode: lockstep, case: full}
scene:
  name: panda3_board
  seed: 1
  physics:
    timestep: 0.001
    gravity: [0.0, 0.0, -9.81]
  object:
    shape: box
    size: [0.9, 0.45, 0.006]
    mass: 0.8
    pose:
      xyz: [0.65, 0.0, 0.35]
      rpy: [0.0, 0.0, 1.5707963267948966]
    friction: [0.4, 0.005, 0.0001]
  grasp_weld:
    solref: [0.05, 1.0]                       # 1.
    solimp: [0.9, 0.95, 0.001, 0.5, 2.0]
  obstacles:
  - name: curved_surface
    shape: cylinder
    radius: 0.05
    length: 0.7
    pose:
      xyz: [0.74, 0.623, 0.35]                # 3.
      rpy: [0.0, 0.0, 0.0]
    friction: [0.4, 0.005, 0.0001]
    contact:                                  # 4.
      solref: [0.1, 1.0]
      solimp: [0.0, 0.95, 0.01, 0.5, 2.0]
  robots:
  - id: 0
    model: panda
    profile: panda_fci
    grasp:
      xyz: [0.0, 0.225, 0.0]
      rpy: [3.141592653589793, 0.0, 0.0]
    joint_noise: {position: 0.0, velocity: 0.0, torque: 0.02}
  - id: 1
    model: panda
    profile: panda_fci
    base:
      xyz: [1.3, 0.3, 0.0]                    # 2.
      rpy: [0.0, 0.0, 3.141592653589793]
    calibration_error:                        # a few mm and tenths of a degree (internal wrenches arise)
      xyz: [0.003, -0.002, 0.001]
      rpy: [0.002, -0.003, 0.004]
    grasp:
      xyz: [0.3, -0.225, 0.0]
      rpy: [3.141592653589793, 0.0, 3.141592653589793]
    joint_noise: {position: 0.0, velocity: 0.0, torque: 0.02}
  - id: 2
    model: panda
    profile: panda_fci
    base:
      xyz: [1.3, -0.3, 0.0]
      rpy: [0.0, 0.0, 3.141592653589793]
    calibration_error:
      xyz: [-0.002, 0.003, -0.001]
      rpy: [-0.003, 0.002, -0.005]
    grasp:
      xyz: [-0.3, -0.225, 0.0]
      rpy: [3.141592653589793, 0.0, 3.141592653589793]
    joint_noise: {position: 0.0, velocity: 0.0, torque: 0.02}
team:
  graph: {topology: directed_ring}            # seed 001, Fig. 2: a 3-node cycle
  consensus_step: 1.0                         # 5. k0 = 1.0 / (1 ms * in-degree 1) = 1000 1/s
  stale_timeout_s: 0.05
  sync: {policy: exact, queue_size: 10, implementation: auto}
controller:
  observer.gain: [50.0]
  observer.damping: 0.005
  external.A: [10.0, 10.0, 15.0, 10.0, 10.0, 10.0]
  external.K: [15.0, 15.0, 25.0, 7.5, 7.5, 7.5]
  external.D: [75.0, 75.0, 75.0, 50.0, 50.0, 50.0]
  external.deadzone: [1.0, 1.0, 1.0, 0.2, 0.2, 0.2]
  internal.M: [15.0, 15.0, 15.0, 5.0, 5.0, 5.0]
  internal.K: [45.0, 45.0, 50.0, 15.0, 15.0, 15.0]
  internal.D: [80.0, 80.0, 80.0, 25.0, 25.0, 25.0]
  internal.deadzone: [0.5, 0.5, 0.5, 0.05, 0.05, 0.05]
  clik.kp: [20.0, 20.0, 20.0, 20.0, 20.0, 20.0]
  control.warmup_s: 0.25
  startup.ramp_s: 0.0                     # 7.
  startup.bias_removal: false             # 7.
trajectory:
  type: arc
  centre_direction: [-1.0, 0.0, 0.0]
  radius: 0.3
  sweep: 0.39269908169872414
  rotation: 0.39269908169872414
  t_hold_start: 2.0
  duration: 15.0
  t_hold_end: 3.0
  profile: quintic
cases:
  positional: {external.enabled: false, internal.enabled: false}
  external: {external.enabled: true, internal.enabled: false}
  internal: {external.enabled: false, internal.enabled: true}
  full: {external.enabled: true, internal.enabled: true}
# every control-path topic at full rate (1 kHz; offline replay needs every tick's inputs); the
# ControllerStatus every 10th tick (100 Hz: it pins the merged banks for the replay's check);
# 3 s between the bridge matching the controllers and its first step, for the recorder to
# subscribe to the bridge's topics (a missed DDS announcement costs one ~3 s period; the
# orchestrator checks it before the first tick and starts again if it lost the race)
recording: {ground_truth_divisor: 1, status_divisor: 10, start_settle_s: 3.0, chunk_interval_s: 0.5}
metrics: {wrench_floor_N: 1.0, t_start_s: 1.0}   # 6.
