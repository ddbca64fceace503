# `make demo` and `make test` each bootstrap .venv from requirements.txt when it is missing.
PYTHON ?= python3
# Another interpreter gets its own environment: `make test PYTHON=python3.12` uses .venv-python3.12.
VENV ?= $(if $(filter python3,$(PYTHON)),.venv,.venv-$(notdir $(PYTHON)))
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
PYTEST_ARGS ?=
# Workers for the tests that start no node (pytest-xdist); those that do run one at a time.
TEST_WORKERS ?= auto

.PHONY: demo test lint bench clean

$(STAMP): requirements.txt setup.py package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m swingfree_ros.demo

# The tests that start no node run on every core; then the node tests (marked `serial`) one at
# a time, alone on the machine: they time a 50 Hz stream. Exit status 5 is a selection that
# left no test in one of the two parts.
test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy
	$(PY) -m pytest -m 'not serial' -n $(TEST_WORKERS) $(PYTEST_ARGS) || [ $$? -eq 5 ]
	$(PY) -m pytest -m serial $(PYTEST_ARGS) || [ $$? -eq 5 ]

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(PY) bench/run_all.py

clean:
	rm -rf .venv .venv-python* build install log .pytest_cache
