# The two commands of the README: `make demo` and `make test`.
# Each sets itself up: a virtual environment in .venv with the package
# installed (Rust core built in release mode) and its test dependencies;
# `make test` also installs Chromium (Debian's package, as root) for the
# viewer's browser tests when it is missing.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SOURCES := pyproject.toml Cargo.toml Cargo.lock $(shell find crates python -type f \( -name '*.rs' -o -name '*.toml' -o -name '*.py' -o -name '*.pyi' \) 2>/dev/null)

.PHONY: demo test setup browser bench bench-optimal bench-chain bench-fixture clean

demo: $(STAMP)
	$(VENV)/bin/manipla demo

test: $(STAMP) browser
	$(VENV)/bin/ruff check python tests benchmarks
	$(VENV)/bin/ruff format --check python tests benchmarks
	$(VENV)/bin/mypy    # python/manipla, every package, as pyproject.toml's [tool.mypy] says
	cargo fmt --check
	cargo clippy --workspace --all-targets --release -- -D warnings
	cargo test --release -p manipla-cube
	$(PY) -m pytest -n 2 --dist worksteal -m "not wall_clock"
	$(PY) -m pytest -m wall_clock

setup: $(STAMP) browser

# Headless Chromium for tests/view (never a browser download: the distribution's package).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing chromium (Debian package) for the viewer's browser tests"; \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } || \
	  echo "note: could not install chromium; the viewer's browser tests will be skipped"; }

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
