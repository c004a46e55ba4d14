# Set-up and entry points. `make demo` and `make test` work on a fresh machine: they create
# .venv, install pllsway with its test dependencies, then run.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-all test-slow venv clean lint bench docs

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/pllsway demo --out demo-output

# `make test`: every test but those marked slow (the statistical checks and the pools under
# signals, minutes each), a line of dots per file; `make test-all`: those too (`make test`,
# then `make test-slow`).
test: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" src tests

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow src tests

test-all: test test-slow

bench: $(STAMP)
	$(BIN)/python -m benchmarks

# ruff (style, imports, mccabe complexity <= 12), radon (no function above rank C: its
# count includes the boolean operators that mccabe's leaves out) and mypy on the whole
# package ([tool.mypy] in pyproject.toml).
lint: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[lint]'
	$(BIN)/ruff check src tests benchmarks
	@out=$$($(BIN)/radon cc --min D --show-complexity src); \
	  if [ -n "$$out" ]; then echo "functions above rank C (radon):"; echo "$$out"; exit 1; fi
	$(BIN)/mypy

clean:
	rm -rf $(VENV) demo-output .pytest_cache

# The documentation site (Sphinx, numpydoc, sphinx-gallery), every example executed; warnings
# are errors. The public data sets come from ../shared/data standing in for their origins
# when that folder is there (offline machines), else from the origins themselves.
DOCS_ORIGIN := $(if $(wildcard ../shared/data),$(abspath ../shared/data),)
docs: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[docs]'
	rm -rf docs/_build docs/auto_examples docs/generated
	$(if $(PLLSWAY_DATASETS_ORIGIN)$(DOCS_ORIGIN),PLLSWAY_DATASETS_ORIGIN=$${PLLSWAY_DATASETS_ORIGIN:-$(DOCS_ORIGIN)},) \
	  MPLBACKEND=Agg $(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	@echo "documentation: docs/_build/html/index.html"
