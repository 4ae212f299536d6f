# The two commands of the README: `make demo` and `make test`.
# Each sets itself up: a virtual environment in .venv with the package
# installed (Rust core built in release mode) and its test dependencies.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SOURCES := pyproject.toml Cargo.toml Cargo.lock $(shell find crates python -type f \( -name '*.rs' -o -name '*.toml' -o -name '*.py' -o -name '*.pyi' \) 2>/dev/null)

.PHONY: demo test setup bench bench-optimal bench-chain bench-fixture clean

demo: $(STAMP)
	$(VENV)/bin/manipla demo

test: $(STAMP)
	cargo test --release -p manipla-cube
	$(PY) -m pytest

setup: $(STAMP)

$(STAMP): $(SOURCES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[test,bench]'
	$(PY) benchmarks/cube_twophase.py

bench-optimal: $(STAMP)
	$(PY) benchmarks/cube_optimal.py --preset large

bench-chain: $(STAMP)
	$(PY) -m pip install --quiet -e '.[test,bench]'
	$(PY) benchmarks/closed_chain.py --runs 20

bench-fixture: $(STAMP)
	$(PY) -m pip install --quiet -e '.[test,bench]'
	$(PY) benchmarks/fixture.py --cpsat-time 60

clean:
	rm -rf $(VENV) target
