# coop: decentralized cooperative manipulation on ROS 2 Jazzy (PyPI wheels), MuJoCo and Pinocchio.
#   make demo    set up, then run the default experiment (seed 001, 3 Pandas + board) into out/demo
#   make test    set up, then run the whole test suite
#   make bench   set up, then run the benchmarks, writing out/bench/*.json
#   make setup   only the set-up (idempotent: .venv, pinned packages, colcon build)
SHELL := /bin/bash
.SHELLFLAGS := -e -o pipefail -c
WS := $(CURDIR)
RUN := source $(WS)/tools/env.sh &&
PYTEST_ARGS ?=

.PHONY: setup demo test bench clean distclean

setup:
	@$(WS)/tools/setup.sh

demo: setup
	@$(RUN) coop-experiment run config/experiments/panda3_board.yaml --case full --out out/demo

test: setup
	@$(RUN) python -m pytest $(PYTEST_ARGS)

bench: setup
	@$(RUN) python benchmarks/run_all.py --out out/bench

clean:
	rm -rf build install log out

distclean: clean
	rm -rf .venv
