# hy51lib: `make figures` reproduces the paper, `make test` runs the tests.
# Every target creates the virtual environment it needs (.venv) by itself.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
export HY51_ROOT := $(CURDIR)
export MPLBACKEND := Agg
# numba's on-disk cache lives beside the sources (__pycache__), so every run after the
# first skips compilation.

.PHONY: all venv test test-fast figures figures-quick report bench clean distclean help

help:
	@echo "make figures        every notebook at paper fidelity (results/paper, figures/, REPRODUCTION.md)"
	@echo "make figures-quick  every notebook on CI parameters (results/ci)"
	@echo "make test           unit tests and every notebook in CI mode"
	@echo "make test-fast      unit tests only (no notebooks, no slow tests)"
	@echo "make bench          benchmarks, as ratios against heyoka.py / scipy in one process"
	@echo "make report         regenerate REPRODUCTION.md from results/paper"
	@echo "make clean          remove CI outputs and caches"

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[all]"
	@touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow and not notebook"

figures: $(STAMP)
	$(BIN)/python -m hy51lib.publish.pipeline run --mode paper

figures-quick: $(STAMP)
	$(BIN)/python -m hy51lib.publish.pipeline run --mode ci

report: $(STAMP)
	$(BIN)/python -m hy51lib.publish.pipeline report

bench: $(STAMP)
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf results/ci .cache/ci .pytest_cache
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -print | xargs rm -rf

distclean: clean
	rm -rf $(VENV) .cache
