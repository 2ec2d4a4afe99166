# Quick start: `make demo` and `make test` both work on a machine with only python3.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# The install step also compiles the numba kernel into its on-disk cache and checks, in a
# fresh process, that a run then loads it without compiling (no first-run compile later).
$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	$(BIN)/python -m safesep.warmup
	$(BIN)/python -m safesep.warmup --check
	touch $(STAMP)

# The demo's own report folder is replaced on each run (--force says so on stderr).
demo: $(STAMP)
	$(BIN)/safesep run -o safesep-report --force

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_montecarlo.py
	$(BIN)/python benchmarks/bench_optimize.py
	$(BIN)/python benchmarks/bench_speed.py

clean:
	rm -rf $(VENV) build src/*.egg-info
