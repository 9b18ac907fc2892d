# make fly  - the paper's test flight (sets everything up first)
# make test - lint, type check and the test suite (sets everything up first)
# make check - lint, type check and the unit tests (no ROS graphs), the fast inner loop
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PKGS   := src/quad_msgs_bridge src/quad_sim src/quad_controller src/quad_tools src/quad_estimators
VENV_STAMP := $(VENV)/.installed
WS_STAMP   := ros_ws/install/.built
TF2_MSGS   := src/tf2_msgs
TF2_STAMP  := $(VENV)/.tf2_msgs
TF2_BUILD  := $(VENV)/build/tf2_msgs
FLY_ARGS   ?=
PYTEST_ARGS ?=
BENCH_ARGS ?=

# DDS stays on loopback unless the caller chose otherwise (docs/design.md pitfall 10).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: setup browser fly test check bench lint typecheck pytest clean

setup: $(WS_STAMP) $(TF2_STAMP)

$(VENV_STAMP): requirements.txt $(addsuffix /setup.py,$(PKGS))
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation $(addprefix -e ,$(PKGS))
	touch $@

# tf2_msgs (TFMessage of /tf and /tf_static) has no wheel: built from src/tf2_msgs with the
# Jazzy wheels' ament_cmake and rosidl, and installed into .venv/ beside geometry_msgs, where
# the venv's Python imports it and rclpy finds its typesupport libraries (.venv/lib). About
# 15 s on two cores. Plain CMake, not colcon: colcon would install it into ros_ws/install.
$(TF2_STAMP): $(VENV_STAMP) $(TF2_MSGS)/package.xml $(TF2_MSGS)/CMakeLists.txt $(wildcard $(TF2_MSGS)/msg/*.msg)
	@command -v g++ >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq g++ >/dev/null; }
	rm -rf $(TF2_BUILD) && mkdir -p $(TF2_BUILD)
	{ $(BIN)/cmake -S $(TF2_MSGS) -B $(TF2_BUILD) -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
		-DCMAKE_INSTALL_PREFIX=$(abspath $(VENV)) -DCMAKE_PREFIX_PATH=$(abspath $(VENV)) \
		-DPython3_EXECUTABLE=$(abspath $(BIN))/python \
	  && $(BIN)/cmake --build $(TF2_BUILD) --parallel 2 && $(BIN)/cmake --install $(TF2_BUILD); } \
		> $(TF2_BUILD).log 2>&1 || { tail -n 40 $(TF2_BUILD).log; exit 1; }
	touch $@

# --symlink-install: the built packages point at src/, so editing Python needs
# no rebuild; new files in config/ or changed package metadata do.
$(WS_STAMP): $(VENV_STAMP) $(wildcard $(addsuffix /package.xml,$(PKGS)) $(addsuffix /setup.cfg,$(PKGS)) config/*/*.*)
	cd ros_ws && ../$(BIN)/colcon --log-base log build --merge-install --symlink-install \
		--event-handlers console_direct- summary+ > /dev/null
	touch $@

fly: setup
	$(BIN)/quadsim fly $(FLY_ARGS)

# A few minutes: writes docs/benchmarks.md and docs/benchmarks.json.
bench: setup
	$(BIN)/quadsim bench $(BENCH_ARGS)

lint: setup
	$(BIN)/ruff check src test
	$(BIN)/ruff format --check src test

typecheck: setup
	$(BIN)/mypy

# The live view's test opens it in a real browser: Debian's headless Chromium, installed as
# root when it is missing (a fresh CI machine has apt-get and no browser).
# Not root (a workstation): a note, and that one test skips saying why.
browser:
	@command -v chromium >/dev/null || { [ "$$(id -u)" != 0 ] && echo "note: no chromium and not root: the live view's browser test will skip"; } || \
		{ apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

pytest: setup browser
	$(BIN)/pytest $(PYTEST_ARGS)

test: lint typecheck pytest

# Under two minutes on two cores: the unit tests in parallel, no integration tests.
check: lint typecheck
	$(BIN)/pytest -q -m "not integration" -n 2

clean:
	rm -rf ros_ws/build ros_ws/install ros_ws/log
