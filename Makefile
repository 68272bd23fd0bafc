# Two commands from a fresh clone: `make book` and `make test`.
# Both create .venv from environment.lock when it is missing or older than the lock.

PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# Sphinx: -W turns warnings (and failing notebook cells) into errors, -n is nitpicky,
# --keep-going reports every problem before failing.
JB_FLAGS := -W -n --keep-going
JB_BUILD := $(BIN)/jupyter-book build . --config book/_config.yml --toc book/_toc.yml \
            --path-output book $(JB_FLAGS)

.PHONY: all book test lint lock clean venv robustness-data benchmark-data figures

all: test book

venv: $(STAMP)

$(STAMP): environment.lock pyproject.toml
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r environment.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation --editable .
	$(BIN)/python -m pip check
	touch $(STAMP)

book: $(STAMP)
	rm -rf book/_build/.doctrees
	MPLBACKEND=Agg $(JB_BUILD)
	@echo "Book: book/_build/html/index.html"

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

test: lint
	MPLBACKEND=Agg $(BIN)/python -m pytest

# Update the references nbval compares: re-execute notebooks in place (every one by default;
# one with NOTEBOOKS=notebooks/04_trajectories.ipynb), then commit them. Their committed outputs
# hold the printed numbers and the fingerprints of the figures (formation.plotting.fingerprint).
# Chapter 11 counts the fingerprints the other chapters print, so it comes last (glob order).
NOTEBOOKS ?= notebooks/*.ipynb
figures: $(STAMP)
	MPLBACKEND=Agg $(BIN)/jupyter nbconvert --to notebook --execute --inplace $(NOTEBOOKS)

# Chapter 8's grids at 1,000 runs per cell (about 25 minutes on two cores), stored in
# data/robustness/. Rerun after a change that moves any simulated value: the chapter re-runs
# part of every grid, and computes a grid itself (and warns) when its table is stale.
robustness-data: $(STAMP)
	$(BIN)/python -m formation grids data/robustness/grids.toml

# The world benchmark's runs (40,000) and its census of 2,500 worlds, about 17 minutes on two
# cores (1,018 s), stored in data/benchmark/;
# its chapter re-runs the first worlds of every cell, as chapter 8 does.
benchmark-data: $(STAMP)
	$(BIN)/python -m formation grids data/benchmark/benchmark.toml

# Regenerate environment.lock from environment.in (needs the package registry).
lock:
	$(PYTHON) -m venv .lock-tools
	.lock-tools/bin/python -m pip install --quiet uv
	.lock-tools/bin/uv pip compile --quiet --generate-hashes --python-version 3.11.7 \
	    environment.in -o environment.lock
	rm -rf .lock-tools

clean:
	rm -rf $(VENV) book/_build .pytest_cache .hypothesis .ruff_cache .lock-tools
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
