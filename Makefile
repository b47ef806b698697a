# hybridlab — the two quickstart commands are `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
LOCK := requirements.lock
VENV_MIN := .venv-min
MIN_STAMP := $(VENV_MIN)/.installed

.PHONY: bench-realtime demo test test-fast test-examples test-min lint format bench clean

# pyproject.toml declares ranges; the lock pins the exact set (every transitive package)
$(STAMP): pyproject.toml $(LOCK)
	@echo "installing hybridlab and its locked dependencies into $(VENV) (first time only, about a minute)"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	@# the packages' bytecode is compiled afterwards on every core, not one file at a time
	$(BIN)/pip install --progress-bar on --no-compile -c $(LOCK) -e ".[test]"
	$(BIN)/python -m compileall -q -j 0 $(VENV)/lib
	$(BIN)/pip freeze --exclude-editable > $(VENV)/installed.txt
	grep -v '^#' $(LOCK) | diff -u - $(VENV)/installed.txt
	touch $(STAMP)

demo: $(STAMP)
	@mkdir -p out/demo
	$(BIN)/hybridlab run examples/ifdl_sdof_demo.toml -o out/demo/ifdl_sdof_demo.h5 --force
	$(BIN)/hybridlab indices out/demo/ifdl_sdof_demo.h5
	$(BIN)/hybridlab report out/demo/ifdl_sdof_demo.h5 -o out/demo/report --force

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks docs/figures tools
	$(BIN)/ruff format --check src tests benchmarks docs/figures tools
	$(BIN)/lint-imports --no-cache
	$(BIN)/mypy
	@# the tests start a few hundred hybridlab processes: each reads the package's bytecode
	@# instead of compiling its 150 modules again (0.6 s a process where the environment
	@# sets PYTHONDONTWRITEBYTECODE)
	$(BIN)/python -m compileall -q src
	MPLBACKEND=Agg $(BIN)/pytest -q -m "not examples and not alone" -n 2 --dist loadfile --durations=15
	MPLBACKEND=Agg $(BIN)/pytest -q -m "alone and not examples" --durations=15

# every example in full, within its rig's limits or tripping as it documents (about 20 min)
test-examples: $(STAMP)
	MPLBACKEND=Agg $(BIN)/pytest -q -m examples

# the quick loop while editing: every test but those marked slow (record-based, long runs)
test-fast: $(STAMP)
	MPLBACKEND=Agg $(BIN)/pytest -q -m "not slow"

# the oldest stack the ranges admit: the lowest declared versions go in first, as in a lab's
# own environment, then `pip install .` beside them must keep them; the fast suite runs there
$(MIN_STAMP): pyproject.toml tools/min_constraints.py
	rm -rf $(VENV_MIN)
	$(PYTHON) -m venv $(VENV_MIN)
	$(VENV_MIN)/bin/pip install --quiet --upgrade pip
	$(PYTHON) tools/min_constraints.py > $(VENV_MIN)/requirements-min.txt
	$(VENV_MIN)/bin/pip install --progress-bar off -r $(VENV_MIN)/requirements-min.txt
	$(VENV_MIN)/bin/pip install --progress-bar off ".[test]"
	$(VENV_MIN)/bin/python tools/min_constraints.py --check
	touch $(MIN_STAMP)

test-min: $(MIN_STAMP)
	MPLBACKEND=Agg $(VENV_MIN)/bin/pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks docs/figures tools
	$(BIN)/ruff format --check src tests benchmarks docs/figures tools
	$(BIN)/lint-imports --no-cache
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format src tests benchmarks docs/figures tools
	$(BIN)/ruff check --fix src tests benchmarks docs/figures tools

bench: $(STAMP)
	$(BIN)/python benchmarks/batch_speedup.py
	$(BIN)/python benchmarks/core_speed.py

bench-realtime: $(STAMP)
	$(BIN)/python benchmarks/realtime_jitter.py

clean:
	rm -rf $(VENV) $(VENV_MIN) out build *.egg-info src/*.egg-info
