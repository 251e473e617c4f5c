# Seed 001's experiment: three Franka Emika Panda arms carry the 90 x 45 x 0.6 cm wooden board
# (0.8 kg) along an arc of radius 0.3 m and angle pi/8 while rotating it pi/8 about z (20 s = 2 s
# still + 15 s motion + 3 s still); the board's leading edge meets a fixed vertical cylinder at
# about t = 11 s. The four case studies (positional, external, internal, full) differ only in the
# two filter switches. Gains are the paper's (section VI). Schema: src/coop_bringup/coop_bringup/scenario.py;
# scene fields: docs/bridge.md; robot parameters: `ros2 run coop_admittance robot_node --help`.
#
# Run: coop-experiment run config/experiments/panda3_board.yaml --case full --out out/demo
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
    solref: [0.05, 1.0]
    solimp: [0.9, 0.95, 0.001, 0.5, 2.0]
  obstacles:
  - name: curved_surface
    shape: cylinder
    radius: 0.05
    length: 0.7
    pose:
      xyz: [0.603, 0.588, 0.35]
      rpy: [0.0, 0.0, 0.0]
    friction: [0.4, 0.005, 0.0001]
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
      xyz: [1.3, 0.3, 0.0]
      rpy: [0.0, 0.0, 3.141592653589793]
    calibration_error:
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
  graph: {topology: directed_ring}
  k0: 500.0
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
recording: {ground_truth_divisor: 1, status_divisor: 10}
metrics: {wrench_floor_N: 1.0}
