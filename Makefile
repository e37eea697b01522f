# Build layer of quad_gait_planner (ROS 2 Jazzy from PyPI wheels in a venv).
#   make venv   - create .venv (python3.11) and install requirements.txt
#   make build  - colcon build of quad_gait_planner (symlink install) + msg_defs/quad_gait_msgs
#                 + msg_defs/tf2_msgs unless the environment has one (not on PyPI; ROS's wins)
#   make lint   - flake8 (pyflakes and pycodestyle at ament's 99 columns; setup.cfg [flake8])
#   make test   - make lint, then pytest -q test, inside scripts/with_env.sh (first installs
#                 Debian's chromium for the browser test when it can: scripts/install_chromium.sh)
#   make test-fast - the pure core only: pytest -m "not ros and not browser and not slow" (no node
#                 processes, no rclpy context, no browser, nothing over ~20 s; markers in pytest.ini)
#   make demo   - the demo executable, inside scripts/with_env.sh (ROBOT=go2: another robot)
#   make clean  - remove build/, install/, log/ (make distclean also removes .venv)
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
.DEFAULT_GOAL := test

PYTHON ?= python3.11
VENV := .venv
WITH_ENV := scripts/with_env.sh
PYTEST_ARGS ?= -q

VENV_STAMP := $(VENV)/.requirements.stamp
# Kept inside install/ so that deleting install/ forces a rebuild.
BUILD_STAMP := install/.colcon-build.stamp

MSG_PKG := msg_defs/quad_gait_msgs
TF2_MSGS_PKG := msg_defs/tf2_msgs
BUILD_INPUTS := package.xml setup.py setup.cfg resource/quad_gait_planner \
	$(wildcard config/*.yaml) $(wildcard config/robots/*.yaml) \
	$(MSG_PKG)/package.xml $(MSG_PKG)/CMakeLists.txt \
	$(wildcard $(MSG_PKG)/msg/*.msg) $(wildcard $(MSG_PKG)/srv/*.srv) \
	$(wildcard $(MSG_PKG)/action/*.action) \
	$(TF2_MSGS_PKG)/package.xml $(TF2_MSGS_PKG)/CMakeLists.txt $(wildcard $(TF2_MSGS_PKG)/msg/*.msg) \
	$(wildcard launch/*.launch.py)

# Succeeds (inside WITH_ENV) when a prefix (.venv, a sourced ROS 2) has a tf2_msgs other than ours.
HAS_ENV_TF2_MSGS := IFS=:; for p in $$AMENT_PREFIX_PATH; do \
	test -e "$$p/share/ament_index/resource_index/packages/tf2_msgs" || continue; \
	grep -qs "<name>tf2_msgs</name>" "$$p/share/tf2_msgs/package.xml" || continue; \
	grep -qs "quad-gait-planner" "$$p/share/tf2_msgs/package.xml" || exit 0; \
	done; exit 1

.PHONY: venv build lint test test-fast demo clean distclean

venv: $(VENV_STAMP)

$(VENV_STAMP): requirements.txt
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --disable-pip-version-check -q -r requirements.txt
	touch $@

build: $(BUILD_STAMP)

# --symlink-install: the Python package is installed in develop mode, so edits to
# quad_gait_planner/*.py (and new modules) need no rebuild. New entry points, new
# config files or message changes do (they are prerequisites of the stamp).
# When the environment has tf2_msgs, a copy built here earlier is removed so it cannot shadow it.
$(BUILD_STAMP): $(VENV_STAMP) $(BUILD_INPUTS)
	if $(WITH_ENV) bash -c '$(HAS_ENV_TF2_MSGS)'; then \
		echo "tf2_msgs: the environment's, $(TF2_MSGS_PKG) not built"; \
		rm -rf build/tf2_msgs install/tf2_msgs; tf2_msgs_pkg=; \
	else \
		echo "tf2_msgs: built from $(TF2_MSGS_PKG)"; tf2_msgs_pkg=$(TF2_MSGS_PKG); \
	fi; \
	$(WITH_ENV) colcon build --symlink-install \
		--paths . $(MSG_PKG) $$tf2_msgs_pkg \
		--cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE=$(CURDIR)/$(VENV)/bin/python \
		--event-handlers console_cohesion+
	touch $@

lint: $(VENV_STAMP)
	$(VENV)/bin/flake8 quad_gait_planner test bench examples

# Debian's chromium for the browser test; never fails (the test then skips, naming why).
test: build lint
	scripts/install_chromium.sh
	$(WITH_ENV) pytest $(PYTEST_ARGS) test

# The packaging and message-conversion tests in it need the overlay too, hence build.
test-fast: build
	$(WITH_ENV) pytest $(PYTEST_ARGS) -m "not ros and not browser and not slow" test

demo: build
	$(WITH_ENV) demo $(if $(ROBOT),--robot $(ROBOT)) $(DEMO_ARGS)

clean:
	rm -rf build install log

distclean: clean
	rm -rf $(VENV)
