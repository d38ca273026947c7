# vs-suite: the two commands of the README.
#   make demo   set up .venv (if needed) and run the main job: the E1 step-response experiment with MFF
#   make test   set up .venv (if needed) and run the test suite (make test-fast: the pure cores only)
#   make lint   ruff (lint + format check), mypy --strict on the pure cores, the layering contracts, duplicates,
#               the document checks (make check-docs)
# Re-running either is fast when nothing changed: each set-up step has a stamp file in .venv.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check -q
# the venv's own site-packages (python3.11 or python3.12), looked up when first needed
SITE = $(shell $(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
# the system's cmake, or the one from PyPI that the deps step puts into the venv when the system has none
CMAKE = $(shell command -v cmake 2>/dev/null || echo $(CURDIR)/$(VENV)/bin/cmake)
CMAKE_PYPI := cmake==3.31.6
BUILD := build/vs_interfaces
MSGS := $(wildcard vs_interfaces/msg/*.msg)
PYTEST_ARGS ?=

.PHONY: setup demo test test-fast test-long check-docs lint mypy-strict bench bench-full reproduce clean distclean

$(VENV)/.stamp-venv:
	@scripts/check_prereqs.sh $(PYTHON)
	$(PYTHON) -m venv $(VENV)
	touch $@

# Third-party dependencies (runtime + test + rosidl build tools), pinned.
$(VENV)/.stamp-deps: $(VENV)/.stamp-venv pyproject.toml requirements-build.txt
	$(PIP) install -r requirements-build.txt
	command -v cmake >/dev/null 2>&1 || $(PIP) install '$(CMAKE_PYPI)'
	$(PY) scripts/print_deps.py | xargs $(PIP) install
	touch $@

# vs_interfaces messages: rosidl generation + build with CMake, installed into the venv prefix.
# The generated package-level __init__.py is empty and is removed so that the source package
# vs_interfaces/ (contract, conversions) owns the import name and joins the generated msg/ via extend_path.
# tf2_msgs (the standard TF messages, not in the PyPI wheels): generated and built the same way, first.
TF2_BUILD := build/tf2_msgs
$(VENV)/.stamp-tf2msgs: $(VENV)/.stamp-deps $(wildcard third_party/tf2_msgs/msg/*.msg) third_party/tf2_msgs/CMakeLists.txt
	rm -rf $(TF2_BUILD) && mkdir -p build
	V=$$(cd $(VENV) && pwd); \
	AMENT_PREFIX_PATH=$$V $(CMAKE) -S third_party/tf2_msgs -B $(TF2_BUILD) -DCMAKE_PREFIX_PATH=$$V \
	  -DCMAKE_INSTALL_PREFIX=$$V -DPython3_EXECUTABLE=$$V/bin/python -DBUILD_TESTING=OFF > build/tf2_msgs.log 2>&1 \
	  && $(CMAKE) --build $(TF2_BUILD) -j2 >> build/tf2_msgs.log 2>&1 \
	  && $(CMAKE) --install $(TF2_BUILD) >> build/tf2_msgs.log 2>&1 \
	  || { tail -40 build/tf2_msgs.log; exit 1; }
	touch $@

$(VENV)/.stamp-msgs: $(VENV)/.stamp-tf2msgs $(MSGS) vs_interfaces/CMakeLists.txt vs_interfaces/package.xml
	rm -rf $(BUILD) && mkdir -p build
	V=$$(cd $(VENV) && pwd); \
	AMENT_PREFIX_PATH=$$V $(CMAKE) -S vs_interfaces -B $(BUILD) -DCMAKE_PREFIX_PATH=$$V -DCMAKE_INSTALL_PREFIX=$$V \
	  -DPython3_EXECUTABLE=$$V/bin/python -DBUILD_TESTING=OFF > build/vs_interfaces.log 2>&1 \
	  && $(CMAKE) --build $(BUILD) -j2 >> build/vs_interfaces.log 2>&1 \
	  && $(CMAKE) --install $(BUILD) >> build/vs_interfaces.log 2>&1 \
	  || { tail -40 build/vs_interfaces.log; exit 1; }
	rm -f $(SITE)/vs_interfaces/__init__.py
	touch $@

# The suite itself, editable (compat mode: the repo root on sys.path, so new modules need no reinstall).
$(VENV)/.stamp-pkg: $(VENV)/.stamp-msgs pyproject.toml
	$(PIP) install --no-deps --no-build-isolation -e . --config-settings editable_mode=compat
	touch $@

setup: $(VENV)/.stamp-pkg

demo: setup
	$(VENV)/bin/vs-run e1_step --mff on

# The tiers (markers set by vs_testing/tiers.py, see there): graph = starts node processes (tests/graph/ or the
# ros_graph fixtures), process = starts another process, docs = checks documents and golden files, long.
# test: everything CI needs but the document checks (make lint runs those).
test: setup
	$(PY) -m pytest -m "not long and not docs" $(PYTEST_ARGS)

# The pure cores: no process, no ROS graph, no document, none of the few that take seconds (slow).
test-fast: setup
	$(PY) -m pytest -m "not graph and not process and not docs and not long and not slow" $(PYTEST_ARGS)

# The minutes-long reliability runs (each node killed in turn, hangs, two network namespaces; ~5 min more).
test-long: setup
	$(PY) -m pytest -m long $(PYTEST_ARGS)

# Documents, generated tables and golden files against the code, and the layering contracts' own test
# (tests/docs/, and the tests vs_testing/tiers.py names in DOC_CHECKS). No PYTEST_ARGS: .ci/run's are make test's.
check-docs: setup
	$(PY) -m pytest -q -m docs

# The pure modules that mypy checks with --strict (no rclpy: math cores, parameter tables, document builders).
MYPY_STRICT := vs_interfaces/se3.py vs_interfaces/camera.py vs_interfaces/paper.py vs_interfaces/kinematics.py \
	vs_servo/safety.py vs_servo/goals.py vs_recognition/pairing.py vs_sim/amplifier.py \
	vs_mobile_target/odometry.py vs_mobile_target/controller.py vs_mobile_target/drive.py \
	vs_sim/lockstep.py vs_sim/resume.py vs_sim/rig.py vs_servo/joint_matching.py vs_interfaces/plausibility.py vs_interfaces/health.py \
	vs_interfaces/params.py vs_interfaces/provenance.py vs_interfaces/runtime.py \
	vs_sim/params.py vs_servo/params.py vs_recognition/params.py vs_mobile_target/params.py \
	vs_sim/settings.py vs_servo/settings.py vs_recognition/settings.py vs_mobile_target/settings.py \
	vs_recognition/recogniser.py vs_recognition/ga.py vs_recognition/presets.py vs_recognition/lens_check.py vs_recognition/viz.py \
	vs_mobile_target/profiles.py vs_mobile_target/target.py vs_mobile_target/world.py \
	vs_analysis/statistics.py vs_analysis/runs.py vs_analysis/claims.py vs_analysis/template.py vs_analysis/tables.py \
	vs_analysis/prose.py vs_analysis/paths.py vs_analysis/results_doc.py \
	vs_bringup/presets.py vs_bringup/msgtypes.py vs_bringup/loss_count.py vs_bringup/replay_core.py
# Production code for `duplicates` (tests and benchmarks may repeat themselves).
PRODUCTION := vs_

mypy-strict: setup
	$(VENV)/bin/mypy $(MYPY_STRICT)

# Every step runs, and the target fails if any failed (so one run shows everything to fix).
lint: setup
	@fail=0; \
	echo "== ruff check"; $(VENV)/bin/ruff check . || fail=1; \
	echo "== ruff format --check"; $(VENV)/bin/ruff format --check . || fail=1; \
	echo "== mypy --strict (pure cores)"; $(MAKE) -s mypy-strict || fail=1; \
	echo "== lint-imports (layering, pyproject.toml [tool.importlinter])"; $(VENV)/bin/lint-imports --no-cache || fail=1; \
	echo "== duplicates (production code)"; $(PY) scripts/check_duplicates.py $(PRODUCTION) || fail=1; \
	echo "== check-docs (documents and golden files, pytest -m docs)"; $(MAKE) -s check-docs || fail=1; \
	exit $$fail

# <= 15 min: each benchmark with short settings and its own time budget (benchmarks/run_all.py); results in
# benchmarks/results/*.json, the README goals table and docs/performance.md regenerated. bench-full: full settings.
bench: setup
	$(PY) benchmarks/run_all.py

bench-full: setup
	$(PY) benchmarks/run_all.py --full

reproduce: setup
	$(VENV)/bin/vs-run reproduce

clean:
	rm -rf build runs .pytest_cache

distclean: clean
	rm -rf $(VENV)
