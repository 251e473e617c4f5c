# Seed 001's experiment (panda3_board.yaml) paced by the wall clock instead of lockstep: the bridge
# publishes every arm state at its wall time and a command that is not back by the next one counts
# as missed (20 in a row stop the arm with COMMUNICATION_VIOLATION, as on a real Panda).
#
# realtime_factor 0.1: simulated time runs at a tenth of the wall clock (controllers at 100 Hz of
# wall time, each 1 ms control cycle gets 10 ms), so the whole 20 s trial takes ~3.5 minutes.
# Why not faster on the 2-core development machine: the 1 kHz of the FCI (factor 1) needs ~4.4 ms
# of CPU per 1 ms cycle for 3 robot nodes + bridge (README, loop benchmark); at 0.25 (250 Hz) the
# cycles fit, but the machine stalls a process for up to ~100 ms now and then, which is 25 missed
# commands in a row at 4 ms per cycle: the arms stopped with COMMUNICATION_VIOLATION within the
# 20 s. At 0.1 such a stall is 10 cycles, below the FCI's limit of 20.
#
# Run: coop-experiment run config/experiments/panda3_board_realtime.yaml --case full --out out/rt
# (also --case positional|external|internal, or compare).
extends: panda3_board.yaml
experiment:
  name: panda3_board_realtime
  description: 'seed 001 in real time at a tenth of the wall clock (100 Hz wall)'
  mode: realtime
bridge:
  realtime_factor: 0.1
