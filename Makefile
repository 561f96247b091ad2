# reflexsim: `make demo` runs the race on defaults, `make test` runs the suite.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
APT_PACKAGES := ngspice libngspice0-dev gcc-avr avr-libc binutils-avr arduino-core-avr \
	simavr libsimavr-dev libsimavrparts1 python3-venv python3-dev libffi-dev gcc

.PHONY: setup system-packages demo test lint firmware serve benchmarks clean

setup: system-packages $(STAMP)

system-packages:
	@bash .ci/system-packages $(APT_PACKAGES)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PY) -m venv $(VENV)
	@$(BIN)/python -m pip install -q --upgrade pip
	@$(BIN)/python -m pip install -q -e '.[test]'
	@touch $(STAMP)

demo: setup
	$(BIN)/reflexsim race --plot race.png --json
	@echo "reflexsim is installed in $(VENV)/: run 'source $(VENV)/bin/activate' to put it on PATH" >&2

test: setup
	$(BIN)/ruff check .
	@bash .ci/pytest $(BIN)/python -m pytest $(PYTEST_ARGS)

lint: setup
	$(BIN)/ruff check .

firmware: setup
	$(BIN)/reflexsim firmware build

serve: setup
	$(BIN)/reflexsim serve --pty

benchmarks: setup
	$(BIN)/python benchmarks/run.py --json

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
