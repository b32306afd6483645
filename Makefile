# ergsim: `make run` and `make test` are all a new user needs (each creates .venv if needed).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup run test lint bench docs docs-figures docs-performance campaign fuzz clean

setup: $(STAMP)

# The compiled ERG kernel (src/erg_kernel) is built by the install: a change to it re-installs.
# The build requirements (pyproject.toml's build-system, and cmake/ninja where scikit-build-core
# finds none fit on the machine: what an isolated build would add) go into .venv and the kernel
# is built without isolation into build/, so a later wheel (tests/test_wheel.py) reuses it.
$(STAMP): pyproject.toml CMakeLists.txt $(wildcard src/erg_kernel/*)
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "ergsim needs Python >= 3.11, found " + sys.version.split()[0])'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $$($(BIN)/python -c 'import tomllib; print(" ".join(tomllib.load(open("pyproject.toml", "rb"))["build-system"]["requires"]))')
	more=$$($(BIN)/python -c 'from scikit_build_core.build import get_requires_for_build_editable as more; print(" ".join(more()))'); \
	  test -z "$$more" || $(BIN)/python -m pip install --quiet $$more
	$(BIN)/python -m pip install --quiet --no-build-isolation -e '.[dev,ray]'
	touch $(STAMP)

# A paper experiment (Exp. 3, the wall with its DSM): log, summary and figures under outputs/.
run: setup
	$(BIN)/ergsim run scenarios/exp3_wall_with_dsm.yaml --plot

# Style, then the import layers of .importlinter (docs/architecture.md#layers).
lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports --no-cache
	$(BIN)/mypy

# Lint, the whole suite (on both cores: pytest-xdist, the tests sharing a module's fixture or a
# Ray instance kept on one worker), the paper's experiments replayed against their claims, 20
# random static-obstacle scenes that must not be violated with the default terminal set, and 20
# random limits scenes in which no Franka limit may be exceeded (always run afresh, --force: the
# rows of an interrupted `make test` are dropped, not resumed with older code).
TEST_WORKERS ?= 2
test: lint
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup --durations=15
	$(BIN)/ergsim replay scenarios -j 2
	$(BIN)/ergsim campaign -n 20 -j 2 --terminal default --quiet --force -o outputs/campaign-test
	$(BIN)/ergsim campaign --kind limits -n 20 -j 2 --terminal default --quiet --force -o outputs/limits-test

# The fuzzer of tests/test_fuzz.py (make test runs it with a fixed seed and few examples) with
# 400 examples per input kind, a fresh seed each time and every input that validates run
# (ERGSIM_FUZZ_SEED=N repeats a seed; about 15-30 min on 2 cores).
FUZZ_EXAMPLES ?= 400
fuzz: setup
	ERGSIM_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/python -m pytest tests/test_fuzz.py -q --hypothesis-show-statistics

bench: setup
	$(BIN)/ergsim bench

# The docs' figures (docs/figures/*.png): Exp. 1, 3, 5 and 6 re-run and drawn at a small size
# (Exp. 5 and 6 with both body models and the paper's event times marked), and this machine's
# timings (docs/performance-measured.md, generated: `ergsim bench --markdown`, each table headed by
# the command, the CPU, the load average and the commit). About 10-15 min on 2 cores.
DOCS_RUNS := outputs/docs
HUMAN_RUNS := exp5_human_static_reference exp5_human_static_reference_capsules \
  exp6_human_follow_reference exp6_human_follow_reference_capsules
docs: docs-figures docs-performance

docs-figures: setup
	$(BIN)/ergsim run scenarios/exp1_obstacle_free.yaml scenarios/exp3_wall_with_dsm.yaml \
	  $(HUMAN_RUNS:%=scenarios/%.yaml) -o $(DOCS_RUNS) --quiet
	$(BIN)/ergsim plot $(DOCS_RUNS)/exp1_obstacle_free/exp1_obstacle_free.mcap -o docs/figures/exp1 --dpi 60 \
	  --figure joint_references --figure dsm
	$(BIN)/ergsim plot $(DOCS_RUNS)/exp3_wall_with_dsm/exp3_wall_with_dsm.mcap -o docs/figures/exp3 --dpi 60 \
	  --figure clearances --figure end_effector
	for run in $(HUMAN_RUNS); do \
	  $(BIN)/ergsim plot $(DOCS_RUNS)/$$run/$$run.mcap -o docs/figures/$$run --dpi 60 --events \
	    --figure clearances --figure dsm || exit 1; \
	done

PERFORMANCE := docs/performance-measured.md
BENCH := $(DOCS_RUNS)/bench
docs-performance: setup
	mkdir -p $(BENCH)
	$(BIN)/ergsim bench --whole --markdown $(BENCH)/0-whole-runs.md
	$(BIN)/ergsim bench --whole scenarios/exp1_obstacle_free.yaml --set rates.erg=1000 --set erg.update=literal \
	  --markdown $(BENCH)/0-whole-runs-1khz.md
	$(BIN)/ergsim bench scenarios/exp6_human_follow_reference.yaml --duration 10 --kernel both \
	  --markdown $(BENCH)/1-exp6.md
	$(BIN)/ergsim bench scenarios/exp1_obstacle_free.yaml scenarios/exp6_human_follow_reference.yaml --duration 3 \
	  --kernel both --set rates.erg=1000 --set erg.update=literal --markdown $(BENCH)/2-literal-1khz.md
	$(BIN)/ergsim bench --duration 5 --markdown $(BENCH)/3-every-scenario.md
	$(BIN)/ergsim bench --sweep 16 --duration 4 --markdown $(BENCH)/4-sweep.md
	$(BIN)/ergsim bench --log --markdown $(BENCH)/5-log.md
	$(BIN)/ergsim bench --imports --repeats 5 --markdown $(BENCH)/6-imports.md
	{ printf '%s\n\n' '# Performance on this machine (generated)' \
	  'Generated by `make docs` (do not edit: run it again). Each table is headed by the command that measured it, the machine, its load average and the commit; what the parts are and why they cost what they do is in [performance.md](performance.md).' \
	  'Tables: (0) whole runs as `ergsim run` makes them, log written, each in a fresh process (Exp. 1, Exp. 6 with both body models, then Exp. 1 with the literal update at 1 kHz): wall time per part, the floor of the same run (its ERG ticks and its PyBullet calls), run / floor and real-time factor against their targets, the start-up'"'"'s stages; (1) Exp. 6, the heaviest scenario, first 10 s at 100 Hz with the safeguarded update, both ERG kernels, their ratio and the floor (100 steps of bare Pinocchio calls); (2) Exp. 1 and 6 at 1 kHz with the literal update, both kernels; (3) every scenario whose ERG is enabled, first 5 s, the default kernel; (4) sweep throughput, 16 cases of 4 s with each executor and worker count, and Ray'"'"'s overhead per case; (5) writing the log, per message in this format (with the compiled block and encoders, and with its Python path alone) and the older JSON one, and per tick in 3 s of Exp. 6 written both ways ([log.md](log.md)); (6) what `ergsim run` of Exp. 6 imports (python -X importtime), by package. The real-time factors are of the loop without a log.'; \
	  for page in 0-whole-runs 0-whole-runs-1khz 1-exp6 2-literal-1khz 3-every-scenario 4-sweep 5-log 6-imports; do cat $(BENCH)/$$page.md; echo; done; } > $(PERFORMANCE)

# 500 random static scenes and 500 random limits scenes, the paper's terminal set against
# ergsim's, and 200 limits scenes on the identified plant with its tightening
# (configs/tightening_identified.yaml); their tables are the records in docs/terminal-sets.md.
campaign: setup
	$(BIN)/ergsim campaign -n 500 -j 2 --terminal both --quiet -o outputs/campaign500
	$(BIN)/ergsim campaign --kind limits -n 500 -j 2 --terminal both --quiet -o outputs/limits500
	$(BIN)/ergsim campaign --kind limits -n 200 -j 2 --plant identified --terminal default \
	  --include configs/tightening_identified.yaml --quiet -o outputs/limits-identified200

clean:
	rm -rf $(VENV) build *.egg-info
