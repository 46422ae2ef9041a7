# Two commands for a fresh machine with only python3:
#   make demo   -- create .venv, install jumpnav, run the main job
#   make test   -- create/update .venv with the test extras, run the whole suite
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip

.PHONY: demo test test-fast bench clean

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet -e '.[test]'
	touch $@

demo: $(VENV)/.installed
	$(VENV)/bin/jumpnav demo --out demo-report

# one BLAS/OpenMP thread per process, so that IPOPT solves running side by side on a small
# machine do not thrash
THREADS := OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1

test: $(VENV)/.installed
	$(THREADS) $(PY) -m pytest -q

# the inner loop: no IPOPT solve, no closed-loop run (tests/conftest.py enforces it)
test-fast: $(VENV)/.installed
	$(THREADS) JUMPNAV_TEST_FAST=1 $(PY) -m pytest -q -m "not slow"

bench: $(VENV)/.installed
	$(PIP) install --quiet -e '.[test,bench]'
	$(PY) -m benchmarks.run_all

clean:
	rm -rf $(VENV) demo-report .pytest_cache
