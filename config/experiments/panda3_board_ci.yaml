# CI-sized variant of seed 001's experiment (panda3_board.yaml): the same cell, scene, gains,
# graph and cases, on a 3 s trial, for the test suite (test_experiment_run.py).
#
# What it covers: the whole pipeline with real processes (bridge, 3 robot nodes, recorder), the
# start-up, 3000 lockstep steps, the filters going live after the warm-up, and a CONTACT: the same
# arc (radius 0.3 m, pi/8, rotation pi/8) is run in 2 s instead of 15 s (0.5 s still, 2 s motion,
# 0.5 s still), so the board meets the same cylinder at the same 68 % of the arc, at about
# t = 0.5 + 0.6 * 2 = 1.7 s (quintic law: s(0.6) = 0.68), and pushes on it for about 1.3 s.
# Every metric of metrics.json is therefore defined. It does not cover the slow 20 s motion of the
# paper (7.5x faster here: peak CoM speed 0.11 m/s, yaw rate 0.37 rad/s), so its numbers are not
# the experiment's.
#
# Run: coop-experiment run config/experiments/panda3_board_ci.yaml --case full --out out/ci
extends: panda3_board.yaml
experiment:
  name: panda3_board_ci
  description: 'seed 001 cell, 3 s CI variant: the arc in 2 s, contact at about 1.7 s'
  duration_s: 3.0
trajectory:
  t_hold_start: 0.5
  duration: 2.0
  t_hold_end: 0.5
