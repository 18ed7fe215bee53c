# Quick start targets. Each creates the environment (.venv) when it is missing.
#   make book   build the book (HTML in _build/html/index.html)
#   make test   lint, unit tests, every chapter executed with nbmake, the HTML built with -W
#   make unit   the unit tests only (tests/, without executing the chapters)
#   make lint   ruff: lint rules and formatting of the package, tools, tests and chapters
#   make bench  the top_k performance benchmark (needs ~6 GiB RAM)
#   make performance  docs/performance.md from the benchmarks' results (benchmarks/results/)
#   make student  copies of the chapters without their solutions, in student/
#   make mutation  mutation testing of the core modules (mutmut; docs/mutation.md)
#   make cache  render the book's worlds and describe their images once (before a class)
#   make env    only create the environment

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.hopslite-installed

# No progress bars in the built book (hopslite's bars stay on in Jupyter).
export HOPSLITE_PROGRESS ?= 0

# The real data beside the repository, when present; see docs/data_layout.md.
ifneq ($(wildcard ../shared/data),)
export HOPSLITE_DATA ?= $(abspath ../shared/data)
endif

.PHONY: env book test unit lint bench performance cache student mutation clean

$(STAMP): requirements.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

env: $(STAMP)

book: $(STAMP)
	$(VENV)/bin/jupyter-book build . --warningiserror --keep-going
	@echo "The book is in _build/html/index.html"

unit: $(STAMP)
	$(PY) -m pytest tests

# One style (configuration in pyproject.toml [tool.ruff]); `ruff check --fix .` and
# `ruff format .` apply it.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

# The lint, then unit tests and every chapter (executed once, by nbmake, in a staged
# copy of the book), then a scan of the executed outputs for debris (warnings, paths, progress
# bars), then the HTML of that executed copy built with warnings as errors, then
# checks of the built HTML (links, images; pages and equations in headless chromium
# when it is installed). The first pytest runs on $(WORKERS) workers (pytest-xdist,
# work stealing; the chapters first, see tests/conftest.py): a world or descriptor
# file that two workers miss at once is computed by one while the other waits
# (hopslite.data.cache.entry_lock). tests/outputs and tests/html read the executed
# chapters and the built HTML, so they run after those exist, not beside the chapters.
WORKERS ?= 2

test: lint
	rm -rf _test_book
	$(PY) tools/stage_book.py _test_book
	$(PY) -m pytest -n $(WORKERS) --dist worksteal tests $$(cat _test_book/chapters.txt) --ignore=tests/outputs --ignore=tests/html --nbmake --nbmake-timeout=1800 --overwrite --durations=15
	HOPSLITE_EXECUTED_BOOK=$(CURDIR)/_test_book $(PY) -m pytest tests/outputs
	$(VENV)/bin/jupyter-book build _test_book --warningiserror --keep-going
	HOPSLITE_BUILT_HTML=$(CURDIR)/_test_book/_build/html $(PY) -m pytest tests/html

bench: $(STAMP)
	$(PY) benchmarks/bench_top_k.py --json

# docs/performance.md, rendered from the JSON results the benchmarks write with --json.
performance: $(STAMP)
	$(PY) tools/performance_page.py

# Every world, landmark render, descriptor and augmentation the chapters use, once,
# into ~/.cache/hopslite (or $$HOPSLITE_CACHE), with a progress bar.
cache: $(STAMP)
	HOPSLITE_PROGRESS=1 $(PY) tools/fill_cache.py

# Student copies of the chapters: every exercise, no solution (open with jupyter lab student/).
student: $(STAMP)
	$(PY) tools/student.py student

# Mutation testing of the core (hdc, similarity, maps, metrics, _validation) against
# their fast unit tests; configuration in pyproject.toml [tool.mutmut], survivors
# explained in docs/mutation.md. Not part of `make test` (too slow for CI).
mutation: $(STAMP)
	rm -rf mutants
	$(VENV)/bin/mutmut run --max-children 2
	$(PY) tools/mutation_score.py

clean:
	rm -rf _build mutants
