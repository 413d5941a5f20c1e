# Two commands on a fresh machine: `make demo` and `make test`. Both build .venv from nothing.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint typecheck pytest bench clean

$(STAMP): pyproject.toml setup.py steadyarm/_kernels.c $(wildcard steadyarm/csrc/*.c steadyarm/csrc/*.h)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[sim,dev,remote,ray]"
	touch $(STAMP)

demo: $(STAMP)
	@# MuJoCo's offscreen pictures need OSMesa (Debian libosmesa6); without it the report is
	@# still written and says why the pictures are missing.
	@dpkg -s libosmesa6 >/dev/null 2>&1 || (apt-get update -qq && apt-get install -y -qq libosmesa6) \
		|| echo "libosmesa6 could not be installed: the report will have no pictures"
	MUJOCO_GL=$${MUJOCO_GL:-osmesa} $(BIN)/steadyarm demo --report report

test: $(STAMP) lint typecheck pytest

lint: $(STAMP)
	$(BIN)/ruff check steadyarm tests benchmarks examples setup.py
	$(BIN)/ruff format --check steadyarm tests benchmarks examples setup.py

typecheck: $(STAMP)
	$(BIN)/mypy

pytest: $(STAMP)
	@# the controller and fuzz tests run on each backend (tests/conftest.py), and
	@# tests/test_kernels.py checks every compiled kernel against its NumPy reference;
	@# tests/report/test_browser.py loads a report in headless Chromium (Debian chromium)
	@# and tests/report/test_clips.py renders MuJoCo offscreen (Debian libosmesa6)
	@dpkg -s chromium libosmesa6 >/dev/null 2>&1 \
		|| (apt-get update -qq && apt-get install -y -qq chromium libosmesa6) \
		|| echo "chromium or libosmesa6 could not be installed: the browser and clip tests will fail"
	MUJOCO_GL=$${MUJOCO_GL:-osmesa} $(BIN)/pytest

bench: $(STAMP)
	$(BIN)/python -m pip install -q -e ".[sim,dev,bench]"
	$(BIN)/python benchmarks/bench_torque_limit_model.py
	$(BIN)/python benchmarks/bench_arm_limiter.py

clean:
	rm -rf $(VENV) report .pytest_cache .mypy_cache .ruff_cache build steadyarm/*.so
