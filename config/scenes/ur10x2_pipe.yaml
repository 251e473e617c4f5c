# Seed 000 cell (scenario 1, circle): two position-controlled industrial arms on EtherCAT drives
# (CiA 402 cyclic synchronous position, 5 ms) with wrist F/T sensors (5 ms), carrying a rigid
# cylinder (0.2 m long, radius 0.05 m, 1000 kg/m^3 -> 1.571 kg). Schema: docs/bridge.md.
#
# The arms are UR10s: the paper's ESTUN ER16 has no public kinematic or dynamic model; the UR10
# (10 kg payload, 1.3 m reach) is the nearest 6-axis industrial arm available offline.
#
# Layout: robot 1's base at [0, -1.5, 0] as in the paper. The paper's object frame [0.8, -0.75, 0.85]
# with the circle of radius 0.25 m is out of the UR10's reach (the ER16 reaches 1.6 m): already
# the start pose leaves the arms stretched, and the far side of the circle is ~0.2 m beyond reach.
# The object frame is therefore moved to [0.6, -0.75, 0.6] (0.2 m closer, 0.25 m lower): for a
# horizontal circle of radius 0.25 m centred there (or starting there) both arms stay >= 0.77 rad
# inside their joint ranges with a Jacobian smallest singular value >= 0.17 (test_scene_files.py).
#
# Object frame: the pipe axis is object x, turned to world +y (yaw = pi/2), so it spans the gap
# between the two arms. Each end effector (the tool centre point, on the pipe axis, "the centre of
# the end effector coincides with the centre axis of the cylinder") holds one end of the pipe
# (object x = +-0.1 m) with its z axis pointing along the pipe axis, into the pipe.
scene:
  name: ur10x2_pipe
  seed: 0
  physics:
    timestep: 0.001
    gravity: [0.0, 0.0, -9.81]
  object:
    shape: cylinder
    radius: 0.05
    length: 0.2
    density: 1000.0
    pose: {xyz: [0.6, -0.75, 0.6], rpy: [0.0, 0.0, 1.5707963267948966]}
  grasp_weld:
    solref: [0.02, 1.0]
    solimp: [0.9, 0.95, 0.001, 0.5, 2.0]
  obstacles: []
  robots:
    - id: 0
      model: ur10
      profile: estun_ethercat
      grasp: {xyz: [0.1, 0.0, 0.0], rpy: [1.5707963267948966, 0.0, -1.5707963267948966]}
      q_guess: [-0.853, -1.243, 1.642, 2.742, -2.289, 3.142]
      following_error_window: 0.02
      tool:
        mass: 1.2
        com: [0.0, 0.0, 0.06]
        inertia: [0.004, 0.004, 0.002]
        tcp: {xyz: [0.0, 0.0, 0.12], rpy: [0.0, 0.0, 0.0]}
      ft_sensor:
        bias: [1.5, -0.8, 2.0, 0.05, -0.03, 0.01]
        noise_std: [0.2, 0.2, 0.3, 0.01, 0.01, 0.005]
    - id: 1
      model: ur10
      profile: estun_ethercat
      base: {xyz: [0.0, -1.5, 0.0], rpy: [0.0, 0.0, 0.0]}
      calibration_error: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
      grasp: {xyz: [-0.1, 0.0, 0.0], rpy: [-1.5707963267948966, 0.0, -1.5707963267948966]}
      q_guess: [-2.289, -1.899, -1.642, 0.399, 2.289, 0.0]  # wrist 2 far from 0 and pi (UR wrist singularity)
      following_error_window: 0.02
      tool:
        mass: 1.2
        com: [0.0, 0.0, 0.06]
        inertia: [0.004, 0.004, 0.002]
        tcp: {xyz: [0.0, 0.0, 0.12], rpy: [0.0, 0.0, 0.0]}
      ft_sensor:
        bias: [-1.1, 0.6, 1.4, -0.04, 0.02, -0.01]
        noise_std: [0.2, 0.2, 0.3, 0.01, 0.01, 0.005]
