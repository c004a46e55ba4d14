# Set-up and entry points. `make demo` and `make test` work on a fresh machine: they create
# .venv, install pllsway with its test dependencies, then run.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test venv clean lint bench docs

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/pllsway demo --out demo-output

test: $(STAMP)
	$(BIN)/python -m pytest -q src tests

bench: $(STAMP)
	$(BIN)/python -m benchmarks

lint: $(STAMP)
	$(BIN)/python -m pip install --quiet ruff
	$(BIN)/ruff check src tests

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
