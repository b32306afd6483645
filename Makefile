# ergsim: `make run` and `make test` are all a new user needs (each creates .venv if needed).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup run test lint bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "ergsim needs Python >= 3.11, found " + sys.version.split()[0])'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# A paper experiment (Exp. 3, the wall with its DSM): log and summary under outputs/.
run: setup
	$(BIN)/ergsim run scenarios/exp3_wall_with_dsm.yaml

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# Lint, the whole suite, then the paper's experiments replayed against their claims.
test: lint
	$(BIN)/python -m pytest
	$(BIN)/ergsim replay scenarios -j 2

bench: setup
	$(BIN)/ergsim bench

clean:
	rm -rf $(VENV) build *.egg-info
