# reflexsim: `make demo` runs the race on defaults, `make test` runs the suite.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
APT_PACKAGES := ngspice libngspice0-dev gcc-avr avr-libc binutils-avr arduino-core-avr \
	simavr libsimavr-dev libsimavrparts1 python3-venv python3-dev libffi-dev gcc \
	valgrind

.PHONY: setup system-packages demo test lint typecheck docs firmware serve benchmarks readme clean

setup: system-packages $(STAMP)

system-packages:
	@bash .ci/system-packages $(APT_PACKAGES)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PY) -m venv $(VENV)
	@$(BIN)/python -m pip install -q --upgrade pip
	@$(BIN)/python -m pip install -q -e '.[test,docs]'
	@touch $(STAMP)

demo: setup
	$(BIN)/reflexsim race --plot race.png --json
	@echo "reflexsim is installed in $(VENV)/: run 'source $(VENV)/bin/activate' to put it on PATH" >&2

test: setup
	$(BIN)/ruff check .
	$(BIN)/mypy
	@bash .ci/pytest $(BIN)/python -m pytest $(PYTEST_ARGS)

lint: setup
	$(BIN)/ruff check .

typecheck: setup
	$(BIN)/mypy

# The API reference (Sphinx + numpydoc), warnings as errors: docs/_build/html/index.html.
docs: setup
	$(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html

firmware: setup
	$(BIN)/reflexsim firmware build

serve: setup
	$(BIN)/reflexsim serve --pty

# Measures every benchmark and records the run the README quotes (docs/benchmarks.json).
benchmarks: setup
	$(BIN)/python benchmarks/run.py --json --out docs/benchmarks.json

# Regenerates the README's picture and every marked figure from the commands that print them
# (measured ones from docs/benchmarks.json); `make test` checks they are current.
readme: setup
	$(BIN)/reflexsim race --plot docs/race.png
	$(BIN)/python docs/readme_figures.py --write

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache docs/_build
