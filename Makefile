# act_interface: the two commands of README are `make run` and `make test`.
SHELL := /bin/bash
ENV := source scripts/env.sh &&
# Every ROS process started from here stays on loopback.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: setup run test test-fast bench clean

setup:
	bash scripts/setup.sh

# The main job: the node on the simulated 6-axis arm, a demo program over real ROS services,
# a bag recorded into bags/.
run: setup
	$(ENV) python -m act_interface.tools.demo --robot articulated_6axis --record bags/demo_articulated_6axis.mcap

test: setup
	$(ENV) python -m pytest

test-fast: setup
	$(ENV) python -m pytest -m "not slow"

bench: setup
	$(ENV) python test/benchmarks/run_all.py

clean:
	rm -rf build install log .venv
