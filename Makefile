# act_interface: the two commands of README are `make run` and `make test`.
SHELL := /bin/bash
ENV := source scripts/env.sh &&
# Every ROS process started from here stays on loopback, and refuses network discovery
# settings (act_interface/ros/env.py); the product alone honours them (README "Two computers").
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ACT_INTERFACE_FORCE_LOOPBACK := 1

.PHONY: setup run test test-unit test-fast test-loaded test-repeat test-kit-pairs bench pictures view view-picture clean

setup:
	bash scripts/setup.sh

# The main job: the node on the simulated 6-axis arm, a demo program over real ROS services,
# a bag recorded into bags/.
run: setup
	$(ENV) python -m act_interface.tools.demo --robot articulated_6axis --record bags/demo_articulated_6axis.mcap

# ruff first (scripts/lint.sh, ruff.toml), then mypy (scripts/typecheck.sh, mypy.ini): a lint
# finding or a type error fails the target like a test.
test: setup
	$(ENV) scripts/lint.sh
	$(ENV) scripts/typecheck.sh
	$(ENV) python -m pytest

# The unit layer (CONTRIBUTING.md "Tests"): no ROS and no slow test.  Every test that needs
# ROS is marked `ros`; here the harness makes DDS impossible (test/conftest.py), so a test
# that starts DDS without the mark fails instead.  One worker per core: without DDS none of
# the suite's parallel troubles (CONTRIBUTING.md "Running the suite in parallel") can come;
# on 2 cores 72 s against 122 s serially.
test-unit: setup
	$(ENV) scripts/lint.sh
	$(ENV) scripts/typecheck.sh
	$(ENV) ACT_INTERFACE_TEST_NO_DDS=1 python -m pytest -n auto -m "not ros and not slow"

test-fast: setup
	$(ENV) scripts/lint.sh
	$(ENV) scripts/typecheck.sh
	$(ENV) python -m pytest -m "not slow"

# The whole suite while a bounded CPU hog keeps every core busy (scripts/cpu_hog.py: local
# processes only, stopped with the target); LOADED_RUNS times in a row, stops at a failure.
LOADED_RUNS ?= 3
test-loaded: setup
	@( $(ENV) exec python scripts/cpu_hog.py --max-s 7200 ) & hog=$$!; \
	trap 'kill $$hog 2>/dev/null' EXIT; rc=0; \
	for i in $$(seq $(LOADED_RUNS)); do \
	  echo "test-loaded: run $$i of $(LOADED_RUNS)"; \
	  $(ENV) python -m pytest -p no:cacheprovider || { rc=1; break; }; \
	done; exit $$rc

# Flaky-test guard: the node and fault tests N times; lists every test that flipped.
N ?= 3
test-repeat: setup
	$(ENV) python scripts/test_repeat.py -n $(N)

# The ros2_control conformance kit on all four pairs of arm and command mode (make test runs
# two of them: test_ros2_control.py KIT_PAIRS).
test-kit-pairs: setup
	$(ENV) ACT_KIT_ALL_PAIRS=1 python -m pytest test/test_ros2_control.py -k conformance_kit

bench: setup
	$(ENV) python test/benchmarks/run_all.py

# Pictures of the sample bags, drawn from each bag's own robot model (actctl render, headless):
# bags/<bag>.gif (the run) and bags/<bag>.png (key frames); a bag without robot_description is
# skipped with the reason.
PICTURE_BAGS ?= bags/samples/*.mcap
pictures: setup
	$(ENV) python -m act_interface.tools.render.pictures $(PICTURE_BAGS) --out-dir bags

# The page (actctl view, docs/view.md): the node on the simulated arm, the demo's pick-and-place
# in a loop, and the page on http://127.0.0.1:$(VIEW_PORT)/ (printed); Ctrl-C stops all three.
VIEW_PORT ?= 8080
view: setup
	$(ENV) python -m act_interface.tools.view.session --port $(VIEW_PORT)

# README's picture of the page (docs/view.png): the demo arm after a pick, in headless Chromium.
view-picture: setup
	$(ENV) python scripts/view_picture.py docs/view.png

clean:
	rm -rf build install log .venv
