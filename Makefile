# The two commands a newcomer needs: `make demo` (main job) and `make test` (all tests).
# Both set up everything on a fresh machine: a venv in .venv with the package built by maturin.
PY      := .venv/bin/python
VENV    := VIRTUAL_ENV=$(CURDIR)/.venv PATH=$(CURDIR)/.venv/bin:$(PATH)
EXTRAS  ?= test,rl,bench,ray,video,mpc,datasets,docs,sbx

.PHONY: demo test lint docs rust-test py-test build wheel wheel-smoke bench paper benchmark agents clean

.venv/.deps: pyproject.toml
	python3 -m venv .venv
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "maturin>=1.7,<2"
	touch $@

build: .venv/.deps
	$(VENV) maturin develop --quiet --release --extras $(EXTRAS)

# An abi3 wheel (one file for CPython >= 3.10 on this platform) in dist/; reuses build's compile.
wheel: .venv/.deps
	rm -f dist/halfcar_gym-*.whl
	$(VENV) maturin build --quiet --release --out dist

# The wheel in a clean venv outside the checkout: the README's and examples' day-one commands.
wheel-smoke: wheel
	bash tests/wheel_smoke.sh dist

# Main job: learned agents against the references (quick setting, about a minute).
demo: build
	.venv/bin/halfcar-gym benchmark --quick --out benchmark-results

# The full benchmark (docs/results.md), the paper's tables, and retraining the shipped agents.
benchmark: build
	.venv/bin/halfcar-gym benchmark --out benchmark-results

paper: build
	.venv/bin/halfcar-gym paper --quick

agents: build
	bash agents/train_shipped.sh

lint: .venv/.deps build
	cargo fmt --all -- --check
	cargo clippy --all-targets --features python -- -D warnings
	$(PY) -m ruff check envs agents tests scripts benches examples
	$(PY) -m ruff format --check envs agents tests scripts benches examples

# The documentation site (docs/*.md, the README, the API reference from the docstrings and
# _core.pyi) in docs/_build/html, read afresh every time (-E) so that any warning fails it.
docs: .venv/.deps build
	$(PY) -m sphinx -q -E -W --keep-going -b html docs docs/_build/html

rust-test:
	cargo test --release

py-test: build
	$(PY) -m pytest -q

# wheel-smoke and docs before py-test, so that pytest's line closes the output.
test: lint rust-test wheel-smoke docs py-test

bench: build
	cargo bench
	$(PY) benches/throughput.py --plot docs/throughput.png --write docs/performance.md

clean:
	rm -rf .venv target docs/_build
