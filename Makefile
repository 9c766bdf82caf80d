# Two entry points on a fresh machine: `make run` (the paper's scenarios) and `make test`.
# `run` installs only what `polypus reproduce` needs (the base dependencies); `test` adds the dev extra.
# The packages come through uv (from PyPI, into the venv): about 25 s where pip takes about 2 min on a
# machine with no cache; pip if uv cannot be had or fails (no network to PyPI, say). --compile-bytecode:
# the .pyc files at install, as pip writes them (imports are twice as slow without, where Python is told
# not to write them itself: PYTHONDONTWRITEBYTECODE).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
UV      = $(BIN)/uv pip install --python $(BIN)/python --quiet --compile-bytecode
PIP     = $(BIN)/pip install --quiet

.PHONY: run test bench install clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) uv || echo "uv not available: installing with pip"

# One stamp per set of packages, each remade when pyproject.toml changes.
$(VENV)/.installed-base: pyproject.toml | $(BIN)/python
	$(UV) -e . || $(PIP) -e .
	touch $@

$(VENV)/.installed-dev: pyproject.toml $(VENV)/.installed-base
	$(UV) -e '.[dev]' || $(PIP) -e '.[dev]'
	touch $@

install: $(VENV)/.installed-base

run: $(VENV)/.installed-base
	$(BIN)/polypus reproduce --out polypus-results

test: $(VENV)/.installed-dev
	$(BIN)/python -m pytest -q

bench: $(VENV)/.installed-base
	$(BIN)/python benchmarks/bench_solver.py

clean:
	rm -rf $(VENV) polypus-results
