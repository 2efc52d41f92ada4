# The two front-door commands (see README.md):
#   make demo   set up .venv and run the simulated snake, with and without head correction
#   make test   set up .venv (real rclpy from PyPI, the ament linters) and run the whole suite
# and, on a machine with a sourced ROS 2 Jazzy:
#   make test-ros   colcon build in build/ros_ws, then colcon test of test/ros (the launch
#                   files, ros2 CLI, bags, TF, lifecycle) and colcon test-result --verbose
VENV ?= .venv
PY := $(VENV)/bin/python
OUT ?= results
# DDS stays on this machine: loopback-only Fast DDS profile, localhost discovery, and a
# domain of our own (override ROS_DOMAIN_ID to run two suites at once).
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export FASTRTPS_DEFAULT_PROFILES_FILE := $(CURDIR)/config/dds/fastdds_loopback.xml
export RMW_IMPLEMENTATION := rmw_fastrtps_cpp
export ROS_DOMAIN_ID ?= 57
export MPLBACKEND := Agg

ROS_WS ?= build/ros_ws
# Unit tests that need what only a ROS install has (controller_manager_msgs): make test
# skips them with the reason, make test-ros runs them.
ROS_UNIT_TESTS = test/test_gait_ros2_control_node.py

.PHONY: demo demo-gaits gaits-table test test-compat test-ros bench results tune clean venv-run venv-test

venv-run:
	@tools/bootstrap.sh run

venv-test:
	@tools/bootstrap.sh test

demo: venv-run
	$(VENV)/bin/snake-sim --compare --correction feedback --pipeline --profile realistic \
	  --actuation lx16a \
	  --duration-s 16 --out $(OUT)
	@echo "Open $(OUT)/compare/index.html in a browser (or index.md: plots, videos, report.json)."
	@echo "The commands are in $(VENV)/bin: source $(VENV)/bin/activate (then snake-sim --help)."

# Every gait on its ground, side by side: a top-view plot and video, and the table.
demo-gaits: venv-run
	$(PY) -m snake_sim.evaluation.gait_survey --out $(OUT)/gaits
	@echo "Open $(OUT)/gaits/gaits_top_view.png and gaits_top_view.mp4 (table: gaits.md)"

# Regenerate the gait table of docs/gait.md (bench/gaits.py; about 10 s).
gaits-table: venv-run
	$(PY) bench/gaits.py --write-docs

test: venv-test
	$(PY) -m pytest -q -p no:cacheprovider test

# The same suite against Ubuntu 24.04's numpy 1.26 / scipy 1.11 / OpenCV 4.6 (no rclpy there).
test-compat:
	@SNAKE_VENV=$(CURDIR)/.venv-compat tools/bootstrap.sh compat
	.venv-compat/bin/python -m pytest -q -p no:cacheprovider test \
	  --ignore=test/test_flake8.py --ignore=test/test_pep257.py \
	  --ignore=test/test_copyright.py --ignore=test/test_xmllint.py

# The ROS 2 integration tests (test/ros) against a sourced Jazzy: the package is built with
# colcon in $(ROS_WS) (src/snake_robot is a symlink to this tree) and tested there. The
# unit suite is `make test`; `colcon test` without --pytest-args runs both.
test-ros:
	@if [ -z "$$AMENT_PREFIX_PATH" ] || ! command -v colcon >/dev/null; then \
	  echo 'make test-ros: no ROS 2 sourced; run: source /opt/ros/jazzy/setup.bash' \
	       '(and on the bench: source /opt/ros/jazzy/loopback.sh)'; exit 2; fi
	mkdir -p $(ROS_WS)/src
	ln -sfn $(CURDIR) $(ROS_WS)/src/snake_robot
	cd $(ROS_WS) && colcon build --packages-select snake_robot --event-handlers console_cohesion-
	cd $(ROS_WS) && rm -rf build/snake_robot/test_results build/snake_robot/pytest.xml && \
	  . install/setup.sh && rc=0 && \
	  { colcon test --packages-select snake_robot --event-handlers console_direct+ \
	      --return-code-on-test-failure --pytest-args test/ros $(ROS_UNIT_TESTS) -p no:cacheprovider || rc=$$?; } && \
	  { colcon test-result --test-result-base build/snake_robot --verbose || rc=$$?; } && \
	  exit $$rc

bench: venv-test
	@for b in bench/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

# Regenerate the tuned head-correction tables for n_segments 9, 7 and 12 (about 16 min of
# 2 free cores, --jobs all of them) and docs/results.md (about 5 min).
tune: venv-run
	$(VENV)/bin/snake-tune --table --third --turning --alphas-deg 20,30,41.04,45 \
		--out config/head_correction_table.yaml
	$(VENV)/bin/snake-tune --table --third --turning --n-segments 7 \
		--out config/head_correction_tables/n7_kn1.yaml
	$(VENV)/bin/snake-tune --table --third --turning --n-segments 12 \
		--out config/head_correction_tables/n12_kn1.yaml

# docs/results.md: the runs through the nodes need real rclpy and the messages (the test
# venv), the in-process runs the rest.
results: venv-test
	$(VENV)/bin/snake-results --out docs

clean:
	rm -rf $(VENV) .venv-compat $(OUT) build install log .pytest_cache
