# Two entry points on a fresh machine: `make run` (the paper's scenarios) and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin

.PHONY: run test bench install clean

$(BIN)/polypus: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(BIN)/polypus

install: $(BIN)/polypus

run: install
	$(BIN)/polypus reproduce --out polypus-results

test: install
	$(BIN)/python -m pytest -q

bench: install
	$(BIN)/python benchmarks/bench_solver.py

clean:
	rm -rf $(VENV) polypus-results
