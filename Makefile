# hy51lib: `make figures` reproduces the paper, `make test` runs the tests.
# Every target creates the virtual environment it needs (.venv) by itself, with only
# the extras it needs: figures need the notebook runner, not heyoka.py or Dask.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
FIG_STAMP  := $(VENV)/.figures-stamp
TEST_STAMP := $(VENV)/.test-stamp
DOCS_STAMP := $(VENV)/.docs-stamp
export HY51_ROOT := $(CURDIR)
export MPLBACKEND := Agg
# numba's on-disk cache lives in ~/.cache/hy51lib/numba/<hash of every package source>,
# so every run after the first skips compilation and an edited source recompiles.

.PHONY: all venv test test-fast figures figures-quick report bench html test-html clean distclean help

help:
	@echo "make figures        every notebook at paper fidelity (rewrites figures/, results/paper/, REPRODUCTION.md)"
	@echo "make figures-quick  every notebook on CI parameters (results/ci)"
	@echo "make test           unit tests and every notebook in CI mode"
	@echo "make test-fast      unit tests only (no notebooks, no slow tests)"
	@echo "make bench          benchmarks, as ratios against heyoka.py / scipy in one process"
	@echo "make report         regenerate REPRODUCTION.md from results/paper"
	@echo "make html           the HTML book in _build/html, from the committed notebooks (no re-execution)"
	@echo "make test-html      open every page of the book in headless Chromium and check it"
	@echo "make clean          remove CI outputs and caches"

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(FIG_STAMP): pyproject.toml | $(VENV)/bin/python
	$(BIN)/python -m pip install --quiet -e ".[notebooks]"
	@touch $@

$(TEST_STAMP): pyproject.toml | $(VENV)/bin/python
	$(BIN)/python -m pip install --quiet -e ".[notebooks,test,bench,dask]"
	$(BIN)/python -m pip install --quiet --no-deps "cffconvert==2.0.0"
	@touch $@ $(FIG_STAMP)

venv: $(TEST_STAMP)

test: $(TEST_STAMP)
	$(BIN)/python -m pytest

test-fast: $(TEST_STAMP)
	$(BIN)/python -m pytest -m "not slow and not notebook"

figures: $(FIG_STAMP)
	$(BIN)/python -m hy51lib.publish.pipeline run --mode paper

figures-quick: $(FIG_STAMP)
	$(BIN)/python -m hy51lib.publish.pipeline run --mode ci

report: $(FIG_STAMP)
	$(BIN)/python -m hy51lib.publish.pipeline report

bench: $(TEST_STAMP)
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

$(DOCS_STAMP): $(FIG_STAMP)
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	@touch $@

html: $(DOCS_STAMP)
	$(BIN)/python docs/build.py

test-html: html
	HY51_HTML=1 $(BIN)/python -m pytest tests/html

clean:
	rm -rf results/ci .cache/ci .pytest_cache _build docs/sections docs/_generated docs/api/generated
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -print | xargs rm -rf

distclean: clean
	rm -rf $(VENV) .cache
