# Two entry points on a fresh machine: `make run` (the paper's scenarios) and `make test`.
# `run` installs only what `polypus reproduce` needs (the base dependencies); `test` adds the dev extra.
# The packages come through uv (from PyPI, into the venv): about 25 s where pip takes about 2 min on a
# machine with no cache; pip if uv cannot be had or fails (no network to PyPI, say). uv leaves the .pyc
# files to Python's first imports, which never writes them where PYTHONDONTWRITEBYTECODE is set (then
# every import compiles its sources: `polypus --help` 2.2x the processor time): `test`, which starts
# many processes, has uv compile them all (--compile-bytecode, as pip does); `run` does not, its one
# process would not earn that back (UV_COMPILE_BYTECODE=1 make run to have them).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
UV      = $(BIN)/uv pip install --python $(BIN)/python --quiet
PIP     = $(BIN)/python -m pip install --quiet
# pip goes into the venv only where uv cannot be had or fails (ensurepip alone takes about 5 s).
ENSUREPIP = $(BIN)/python -m ensurepip --upgrade >/dev/null

.PHONY: run test bench install clean

# The venv is made without pip, and uv is put in it by the interpreter's own pip (3.5 s in all, where a
# venv with pip and pip installing uv took 9 s); without a usable pip there, the venv gets its own.
$(BIN)/python:
	$(PYTHON) -m venv --without-pip $(VENV)
	$(PYTHON) -m pip --python $(BIN)/python install --quiet uv 2>/dev/null \
	  || { $(ENSUREPIP) && $(PIP) uv; } || echo "uv not available: installing with pip"

# One stamp per set of packages, each remade when pyproject.toml changes.
$(VENV)/.installed-base: pyproject.toml | $(BIN)/python
	$(UV) -e . || { $(ENSUREPIP) && $(PIP) -e .; }
	touch $@

$(VENV)/.installed-dev: pyproject.toml $(VENV)/.installed-base
	$(UV) --compile-bytecode -e '.[dev]' || { $(ENSUREPIP) && $(PIP) -e '.[dev]'; }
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
