# hy51lib: `make figures` reproduces the paper, `make test` runs the tests.
# Every target creates the virtual environment it needs (.venv) by itself, with only
# the extras it needs: figures need the notebook runner, not heyoka.py or Dask.
# Installs come from the lock files in requirements/ (exact versions and hashes, one
# file per target); `make ... UNLOCKED=1` takes the newest versions pyproject.toml
# allows instead, and `make lock` regenerates the lock files.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
LOCKS  := requirements
ifdef UNLOCKED
TAG := unlocked
# $(1): lock file (unused), $(2): extras
install = $(BIN)/python -m pip install --quiet -e ".[$(2)]"
else
TAG := locked
install = $(BIN)/python -m pip install --quiet --require-hashes -r $(LOCKS)/$(1).txt && \
	$(BIN)/python -m pip install --quiet --no-deps -e .
endif
FIG_STAMP  := $(VENV)/.figures-$(TAG)
TEST_STAMP := $(VENV)/.test-$(TAG)
DOCS_STAMP := $(VENV)/.docs-$(TAG)
export HY51_ROOT := $(CURDIR)
export MPLBACKEND := Agg
comma := ,
# numba's on-disk cache lives in ~/.cache/hy51lib/numba/<hash of the code of every kernel
# module, docstrings and comments left out>, so every run after the first skips
# compilation, an edit of code recompiles and an edit of prose does not.

.PHONY: all venv test test-fast figures figures-quick report verify verify-ci bench html test-html lock clean distclean help

help:
	@echo "make figures        every notebook at paper fidelity (rewrites figures/, results/paper/, REPRODUCTION.md)"
	@echo "                    SCHEDULER=tcp://host:8786: their parallel work on a Dask cluster"
	@echo "                    BODY=phaethon: the sections that apply to a body of reference/bodies.yaml"
	@echo "                    (results/BODY/paper/, figures/BODY/; figures-quick BODY=...: CI mode)"
	@echo "make figures-quick  every notebook on CI parameters (results/ci)"
	@echo "make test           unit tests and every notebook in CI mode"
	@echo "make test-fast      unit tests only (no notebooks, no slow tests)"
	@echo "make bench          benchmarks, as ratios against heyoka.py / scipy in one process"
	@echo "make report         regenerate REPRODUCTION.md from results/paper"
	@echo "make verify         compare results/paper (or DIR=...) with the committed run, key by key"
	@echo "make verify-ci      compare results/ci (from make test) with the committed CI reference"
	@echo "make html           the HTML book in _build/html, from the committed notebooks (no re-execution)"
	@echo "make test-html      open every page of the book in headless Chromium and check it"
	@echo "make lock           regenerate the lock files in requirements/ (exact versions and hashes)"
	@echo "make clean          remove CI outputs and caches"
	@echo "(any target with UNLOCKED=1: install the newest versions pyproject.toml allows)"

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(FIG_STAMP): pyproject.toml $(LOCKS)/figures.txt | $(VENV)/bin/python
	$(call install,figures,notebooks)
	@touch $@

# cffconvert (CITATION.cff validation) pins jsonschema < 4, which breaks nbformat: it is
# installed without its dependencies, beside its own needs in the test extra
$(TEST_STAMP): pyproject.toml $(LOCKS)/test.txt $(LOCKS)/cffconvert.txt | $(VENV)/bin/python
	$(call install,test,notebooks$(comma)test$(comma)bench$(comma)dask)
	$(BIN)/python -m pip install --quiet --no-deps --require-hashes -r $(LOCKS)/cffconvert.txt
	@touch $@ $(FIG_STAMP)

venv: $(TEST_STAMP)

test: $(TEST_STAMP)
	$(BIN)/python -m pytest

test-fast: $(TEST_STAMP)
	$(BIN)/python -m pytest -m "not slow and not notebook"

# `make figures SCHEDULER=tcp://host:8786`: every study's parallel work on a Dask cluster
# (needs the dask extra, which the test environment has; the cache must be shared)
ifdef SCHEDULER
FIG_DEPS  := $(TEST_STAMP)
SCHED_ARG := --scheduler $(SCHEDULER)
else
FIG_DEPS  := $(FIG_STAMP)
SCHED_ARG :=
endif

# `make figures BODY=<key>`: another body of reference/bodies.yaml
BODY_ARG := $(if $(BODY),--body $(BODY),)

figures: $(FIG_DEPS)
	$(BIN)/python -m hy51lib.publish.pipeline run --mode paper $(SCHED_ARG) $(BODY_ARG)

figures-quick: $(FIG_STAMP)
	$(BIN)/python -m hy51lib.publish.pipeline run --mode ci $(BODY_ARG)

report: $(FIG_STAMP)
	$(BIN)/python -m hy51lib.publish.pipeline report

# did a rerun reproduce the committed run?  identical / within tolerance / compatible / differs, per key
DIR ?= results/paper
verify: $(FIG_STAMP)
	$(BIN)/python -m hy51lib.publish.verify $(DIR)

verify-ci: $(FIG_STAMP)
	$(BIN)/python -m hy51lib.publish.verify results/ci --reference reference/ci

bench: $(TEST_STAMP)
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

$(DOCS_STAMP): pyproject.toml $(LOCKS)/docs.txt | $(VENV)/bin/python
	$(call install,docs,notebooks$(comma)docs)
	@touch $@ $(FIG_STAMP)

# The lock: one resolution of every extra (all.txt, versions only), then one file per
# target with exact versions and hashes, constrained to it so that the targets agree.
# Universal (markers per Python version and platform), for Python >= 3.10.
LOCK_FLAGS := --universal --python-version 3.10 --quiet --custom-compile-command "make lock"
lock: | $(VENV)/bin/python
	$(BIN)/python -m pip install --quiet "uv>=0.5"
	$(BIN)/uv pip compile pyproject.toml --all-extras $(LOCK_FLAGS) -o $(LOCKS)/all.txt
	$(BIN)/uv pip compile pyproject.toml --extra notebooks -c $(LOCKS)/all.txt --generate-hashes $(LOCK_FLAGS) -o $(LOCKS)/figures.txt
	$(BIN)/uv pip compile pyproject.toml --extra notebooks --extra test --extra bench --extra dask -c $(LOCKS)/all.txt --generate-hashes $(LOCK_FLAGS) -o $(LOCKS)/test.txt
	$(BIN)/uv pip compile pyproject.toml --extra notebooks --extra docs -c $(LOCKS)/all.txt --generate-hashes $(LOCK_FLAGS) -o $(LOCKS)/docs.txt
	$(BIN)/uv pip compile pyproject.toml --extra live -c $(LOCKS)/all.txt --generate-hashes $(LOCK_FLAGS) -o $(LOCKS)/live.txt
	$(BIN)/uv pip compile $(LOCKS)/cffconvert.in --no-deps --generate-hashes $(LOCK_FLAGS) -o $(LOCKS)/cffconvert.txt

html: $(DOCS_STAMP)
	$(BIN)/python docs/build.py

test-html: html
	HY51_HTML=1 $(BIN)/python -m pytest tests/html

clean:
	rm -rf results/ci .cache/ci .pytest_cache _build docs/sections docs/_generated docs/api/generated
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -print | xargs rm -rf

distclean: clean
	rm -rf $(VENV) .cache
