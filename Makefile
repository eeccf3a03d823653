# fid — developer and user entry points. Every target bootstraps .venv itself.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
FID := $(VENV)/bin/fid
STAMP := $(VENV)/.fid-installed
DEMO_OUT ?= demo_out
# make batch LOGS=dir/ OUT=runs/ PIPELINE=pipelines/x.toml
LOGS ?= sample_data
OUT ?= runs
PIPELINE ?= pipelines/paper-example-1.toml

.PHONY: help venv demo test test-fast bench bench-accuracy lint sample-data clean batch pyc fleet-demo

help:
	@echo "make demo         set up .venv, fit the sample data with both paper pipelines"
	@echo "make test         set up .venv, run the test suite"
	@echo "make test-fast    the test suite without the tests marked slow"
	@echo "make bench        speed benchmarks (prints the tables, writes docs/performance-figures.md)"
	@echo "make bench-accuracy  Monte Carlo accuracy study, paper example, and the real logs"
	@echo "                     against an ARX->OE reference (~20 min + <= 5 min a log; JSON);"
	@echo "                     ACCURACY_ARGS=--real: the real logs only"
	@echo "make lint         ruff check and format, mypy on fid/"
	@echo "make sample-data  regenerate sample_data/ (bit for bit on the CPU that made it)"
	@echo "make batch LOGS=dir/ OUT=runs/ PIPELINE=pipelines/x.toml   fit + report every log"
	@echo "make fleet-demo   30 logs of a fleet through fid batch, fleet report in fleet_demo/"

venv: $(STAMP)

# uv (from PyPI) installs in seconds; plain pip is the fallback when uv cannot be had.
# Both write the bytecode of what they install (uv only when asked; pip by default, asked anyway),
# so no process compiles numpy/scipy/pandas at run time: where Python may not write bytecode
# (PYTHONDONTWRITEBYTECODE=1, as on CI) nothing would ever cache it. The Makefile is a
# prerequisite so a venv made before this rule is redone; compileall (incremental, ~3 s when
# all is compiled) then covers packages the installer found already installed; a third-party
# file that cannot compile (a template, a test of another Python) does not stop the install.
$(STAMP): pyproject.toml Makefile
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@if $(PY) -m pip install -q uv >/dev/null 2>&1 && $(VENV)/bin/uv --version >/dev/null 2>&1; then \
		$(VENV)/bin/uv pip install -q --compile-bytecode -p $(PY) -e '.[dev]'; \
	else \
		$(PY) -m pip install -q --upgrade pip && $(PY) -m pip install -q --compile -e '.[dev]'; \
	fi
	@$(PY) -m compileall -q -j 0 $(VENV)/lib/python*/site-packages >/dev/null || true
	@$(VENV)/bin/rerun analytics disable >/dev/null 2>&1 || true
	@touch $(STAMP)

demo: pyc
	@mkdir -p $(DEMO_OUT)
	$(FID) simulate -o $(DEMO_OUT)/paper_example.csv $(PAPER_SIM) --force
	$(FID) fit sample_data/paper_example.parquet -o $(DEMO_OUT)/paper-example-1 \
		--pipeline pipelines/paper-example-1.toml --force --quiet
	$(FID) fit sample_data/paper_example.parquet -o $(DEMO_OUT)/paper-example-2 \
		--pipeline pipelines/paper-example-2.toml --force --quiet
	$(FID) inspect sample_data/paper_example_ros2.mcap
	$(FID) fit sample_data/paper_example_ros2.mcap -o $(DEMO_OUT)/paper-example-1-mcap \
		--u /u_stamped --y /y_stamped --time header \
		--pipeline pipelines/paper-example-1.toml --force --quiet
	$(FID) fit sample_data/paper_example.parquet -o $(DEMO_OUT)/unknown-alpha \
		--pipeline pipelines/unknown-alpha.toml --force --quiet
	$(FID) report $(DEMO_OUT)/unknown-alpha --quiet
	$(FID) report $(DEMO_OUT)/paper-example-1 --quiet
	$(FID) report $(DEMO_OUT)/paper-example-2 --quiet
	$(FID) report $(DEMO_OUT)/paper-example-1-mcap --quiet
	$(PY) -m fid.demo sample_data/paper_example.csv $(DEMO_OUT)/paper_example.csv \
		$(DEMO_OUT)/paper-example-1 $(DEMO_OUT)/paper-example-2 $(DEMO_OUT)/paper-example-1-mcap \
		$(DEMO_OUT)/unknown-alpha
	@echo "reports: $(DEMO_OUT)/*/report.{html,rrd,mcap} (open the .rrd with: rerun FILE)"

# fid is installed editable, so the installer compiles none of its sources: compile them (and
# the tests' helpers) here. Incremental: only changed files are recompiled.
pyc: $(STAMP)
	@$(PY) -m compileall -q -j 0 fid tests benchmarks

# the suite runs on every core (pytest-xdist), a test file per worker (module fixtures are
# made once); TEST_JOBS=0 runs it in this process alone
TEST_JOBS ?= auto
TEST_ARGS = -q $(if $(filter 0,$(TEST_JOBS)),,-n $(TEST_JOBS) --dist loadfile)

test: pyc
	$(PY) -m pytest $(TEST_ARGS)

test-fast: pyc
	$(PY) -m pytest $(TEST_ARGS) -m "not slow"

# The benchmarks' own extra: nfoursid (N4SID, MIT) for the real-log reference. Not a
# dependency of fid; where it cannot be installed the reference skips N4SID and says so.
BENCH_STAMP := $(VENV)/.bench-extras
$(BENCH_STAMP): $(STAMP)
	@$(VENV)/bin/uv pip install -q --compile-bytecode -p $(PY) 'nfoursid==1.0.2' >/dev/null 2>&1 \
		|| $(PY) -m pip install -q 'nfoursid==1.0.2' >/dev/null 2>&1 \
		|| echo "bench: nfoursid not installed; the real-log reference runs without N4SID"
	@touch $(BENCH_STAMP)

# make bench BENCH_ARGS="--only kernels search" (or "--quick"): some sections, or smaller sizes
BENCH_ARGS ?=
bench: pyc $(BENCH_STAMP)
	$(PY) benchmarks/run.py --markdown docs/performance-figures.md $(BENCH_ARGS)

# make bench-accuracy ACCURACY_ARGS="--quick" (or "--seeds 20 --out x.json", or "--real"
# for only the real logs of benchmarks/data/real/ against the ARX->OE reference)
ACCURACY_ARGS ?=
bench-accuracy: pyc $(BENCH_STAMP)
	$(PY) benchmarks/accuracy.py $(ACCURACY_ARGS)

lint: $(STAMP)
	$(VENV)/bin/ruff check fid tests benchmarks
	$(VENV)/bin/ruff format --check fid tests benchmarks
	$(VENV)/bin/mypy

# The paper's example (Wei et al. 2015, section 4): see sample_data/README.md.
PAPER_SIM := --num 1,2 --den 1,5,10 --alpha 0.6 --x0 0.01,0.01 --input multisine \
	--dt 0.01 --duration 100 --noise-std 0.01 --seed 0

sample-data: pyc
	$(FID) simulate -o sample_data/paper_example.csv $(PAPER_SIM) --force
	$(FID) simulate -o sample_data/paper_example.parquet $(PAPER_SIM) --force
	$(FID) simulate -o sample_data/paper_example.mcap $(PAPER_SIM) --force
	$(FID) simulate -o sample_data/paper_example_ros2.mcap $(PAPER_SIM) --encoding ros2 --force

clean:
	rm -rf $(VENV) $(DEMO_OUT) $(FLEET_OUT) .pytest_cache .ruff_cache .hypothesis

# A fleet of 30 logs (3 units shifted, 1 drifting; fid/batch/_demo.py) through fid batch on a
# local Dask cluster, then the fleet report (docs/batch.md).
FLEET_OUT ?= fleet_demo
FLEET_SEED ?= 0
fleet-demo: pyc
	$(PY) -m fid.batch._demo $(FLEET_OUT) $(FLEET_SEED)
	@mkdir -p $(FLEET_OUT)/runs
	$(FID) batch $(FLEET_OUT)/logs -o $(FLEET_OUT)/runs --pipeline $(FLEET_OUT)/fleet.toml \
		--reports html --time-pattern '(?P<t>\d{8}T\d{6})' --unit-pattern '^(?P<unit>U\d+)_' \
		--html $(FLEET_OUT)/runs/fleet.html --rrd $(FLEET_OUT)/runs/fleet.rrd
	@echo "fleet report: $(FLEET_OUT)/runs/fleet.{html,rrd}; table: $(FLEET_OUT)/runs/summary.csv"

# --- batch: every *.mcap, *.csv, *.parquet in LOGS -> OUT/<name>/, BATCH_JOBS at a time (logs
# that share a name without extension get it back: OUT/a-csv/, OUT/a-parquet/). A log
# is redone only when it or the pipeline changed. A log that fails leaves its error line in
# OUT/<name>/status and does not stop the others; OUT/summary.csv lists all. Log names are
# passed NUL-separated and quoted (tools/batch_one.sh), so spaces, commas and newlines in them
# are fine. A log whose outcome cannot be recorded (its OUT/<name> is a file or a folder fid did
# not write) is named on stderr, and make batch then exits 1 after writing the summary.
BATCH_JOBS ?= 2

batch: pyc
	@mkdir -p "$(OUT)"
	@find "$(LOGS)" -maxdepth 1 -type f \( -name '*.mcap' -o -name '*.csv' -o -name '*.parquet' \) \
		-print0 | sort -z | OUT="$(OUT)" PIPELINE="$(PIPELINE)" FID="$(abspath $(FID))" \
		xargs -0 -r -n 1 -P $(BATCH_JOBS) $(SHELL) tools/batch_one.sh; rc=$$?; \
	$(FID) summary "$(OUT)" -o "$(OUT)/summary.csv" --force || exit $$?; \
	echo "batch: $$(find "$(LOGS)" -maxdepth 1 -type f \( -name '*.mcap' -o -name '*.csv' \
		-o -name '*.parquet' \) -printf . | wc -c) logs -> $(OUT)/summary.csv"; \
	if [ $$rc -ne 0 ]; then echo "batch: some logs could not be recorded in $(OUT) (above)" >&2; \
		exit 1; fi
