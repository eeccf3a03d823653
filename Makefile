# fid — developer and user entry points. Every target bootstraps .venv itself.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
FID := $(VENV)/bin/fid
STAMP := $(VENV)/.fid-installed
OUT ?= demo_out

.PHONY: help venv demo test bench lint sample-data clean

help:
	@echo "make demo         set up .venv, fit the sample data with both paper pipelines"
	@echo "make test         set up .venv, run the test suite"
	@echo "make bench        speed benchmarks (prints a table)"
	@echo "make lint         ruff check"
	@echo "make sample-data  regenerate sample_data/ bit for bit"

venv: $(STAMP)

# uv (from PyPI) installs in seconds; plain pip is the fallback when uv cannot be had.
$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@if $(PY) -m pip install -q uv >/dev/null 2>&1 && $(VENV)/bin/uv --version >/dev/null 2>&1; then \
		$(VENV)/bin/uv pip install -q -p $(PY) -e '.[dev]'; \
	else \
		$(PY) -m pip install -q --upgrade pip && $(PY) -m pip install -q -e '.[dev]'; \
	fi
	@touch $(STAMP)

demo: $(STAMP)
	@mkdir -p $(OUT)
	$(FID) simulate -o $(OUT)/paper_example.csv $(PAPER_SIM) --force
	$(FID) fit sample_data/paper_example.csv -o $(OUT)/paper-example-1 \
		--pipeline pipelines/paper-example-1.toml --force --quiet
	$(FID) fit sample_data/paper_example.csv -o $(OUT)/paper-example-2 \
		--pipeline pipelines/paper-example-2.toml --force --quiet
	$(PY) -m fid.demo sample_data/paper_example.csv $(OUT)/paper_example.csv \
		$(OUT)/paper-example-1 $(OUT)/paper-example-2

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) benchmarks/run.py

lint: $(STAMP)
	$(VENV)/bin/ruff check fid tests benchmarks
	$(VENV)/bin/ruff format --check fid tests benchmarks

# The paper's example (Wei et al. 2015, section 4): see sample_data/README.md.
PAPER_SIM := --num 1,2 --den 1,5,10 --alpha 0.6 --x0 0.01,0.01 --input multisine \
	--dt 0.01 --duration 100 --noise-std 0.01 --seed 0

sample-data: $(STAMP)
	$(FID) simulate -o sample_data/paper_example.csv $(PAPER_SIM) --force
	$(FID) simulate -o sample_data/paper_example.parquet $(PAPER_SIM) --force

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache .hypothesis
