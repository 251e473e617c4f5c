# Seed 001 cell: three Franka Emika Panda arms (FCI, 1 kHz) rigidly grasping the 90 x 45 x 0.6 cm
# wooden board (0.8 kg), with a fixed vertical cylinder (the "curved surface") in the board's way.
# Schema, units and defaults: docs/bridge.md. Frames: docs/conventions.md (world = robot 0's base).
#
# Layout. The board lies flat at z = 0.35 m, its long side (object x) along world y, centre
# (0.65, 0, 0.35). Robot 0 grasps the middle of the near long edge; robots 1 and 2 stand on the far
# side (bases at x = 1.3 m, turned by pi) and grasp the far long edge 0.3 m either side of the
# middle. Every gripper points down (ee z = -world z): roll = pi, pitch = 0 (far from the Euler
# singularity). Reachability was checked (test_scene_files.py) along seed 001's motion, an arc of
# radius 0.3 m and angle pi/8 with a rotation of pi/8 about z, turning either way about a centre
# 0.3 m from the board centre towards robot 0, with every grasp displaced by +-5 cm in x, y and z:
# every joint stays >= 0.4 rad inside its range, and the Jacobian's smallest singular value stays
# >= 0.14 (the Panda's "ready" pose has 0.22).
#
# Obstacle: a placeholder for the experiment author. Placed so that the board's leading short edge
# (object x = +0.45 m) touches it when the counter-clockwise motion has done 68 % of its arc (t = 11 s
# for a 2 s pause + 15 s quintic motion; 10.9 s with a septic law); 8.8 cm clear of the board at the
# start, and never closer when the motion turns clockwise.
#
# Calibration errors (true base = nominal base @ error, error in the nominal base frame) on robots 1
# and 2: a few mm and a few tenths of a degree, the source of internal wrenches; set to 0 for an
# ideal cell.
scene:
  name: panda3_board
  seed: 1
  physics:
    timestep: 0.001
    gravity: [0.0, 0.0, -9.81]
  object:
    shape: box
    size: [0.90, 0.45, 0.006]
    mass: 0.8
    pose: {xyz: [0.65, 0.0, 0.35], rpy: [0.0, 0.0, 1.5707963267948966]}
    friction: [0.4, 0.005, 0.0001]
  grasp_weld:
    solref: [0.02, 1.0]
    solimp: [0.9, 0.95, 0.001, 0.5, 2.0]
  obstacles:
    - name: curved_surface
      shape: cylinder
      radius: 0.05
      length: 0.7
      pose: {xyz: [0.603, 0.588, 0.35], rpy: [0.0, 0.0, 0.0]}
      friction: [0.4, 0.005, 0.0001]
  robots:
    - id: 0
      model: panda
      profile: panda_fci
      grasp: {xyz: [0.0, 0.225, 0.0], rpy: [3.141592653589793, 0.0, 0.0]}
      joint_noise: {position: 0.0, velocity: 0.0, torque: 0.02}
    - id: 1
      model: panda
      profile: panda_fci
      base: {xyz: [1.3, 0.3, 0.0], rpy: [0.0, 0.0, 3.141592653589793]}
      calibration_error: {xyz: [0.003, -0.002, 0.001], rpy: [0.002, -0.003, 0.004]}
      grasp: {xyz: [0.3, -0.225, 0.0], rpy: [3.141592653589793, 0.0, 3.141592653589793]}
      joint_noise: {position: 0.0, velocity: 0.0, torque: 0.02}
    - id: 2
      model: panda
      profile: panda_fci
      base: {xyz: [1.3, -0.3, 0.0], rpy: [0.0, 0.0, 3.141592653589793]}
      calibration_error: {xyz: [-0.002, 0.003, -0.001], rpy: [-0.003, 0.002, -0.005]}
      grasp: {xyz: [-0.3, -0.225, 0.0], rpy: [3.141592653589793, 0.0, 3.141592653589793]}
      joint_noise: {position: 0.0, velocity: 0.0, torque: 0.02}
