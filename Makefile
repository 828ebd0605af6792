# heliotwist: the two commands a new user runs are `make demo` and `make test`.
# Both install missing system packages first (scripts/setup.sh) and are safe to run again.
# Everything builds with the release profile, so tests, the demo and clippy share one build.

CARGO ?= cargo
OUT ?= out

.PHONY: setup demo test lint bench doc slurm-test python python-test

setup:
	@bash scripts/setup.sh

# The main job: the end-to-end closed loop on the thesis's scenario with ideal, quantised and image
# sensing (every camera frame rendered and measured), a summary, summary.json, plots and a rerun
# recording in $(OUT)/.
demo: setup
	$(CARGO) build --release --bin heliotwist
	./target/release/heliotwist demo --out $(OUT)

lint: setup
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

test: lint
	$(CARGO) test --release
	$(MAKE) python-test

# The Python package (python/): a virtual environment in $(VENV) with maturin, numpy and pytest from
# the package index, and the extension module built into it from the same crate, profile and
# target/ as everything else (its first build compiles PyO3 and the library once more for the
# module's features, about 6 minutes here; later builds about 20 s: docs/performance.md).
VENV ?= .venv
PY := $(VENV)/bin/python

python: setup
	@$(PY) -m pip --version >/dev/null 2>&1 || { rm -rf $(VENV); python3 -m venv $(VENV) 2>/dev/null; } || \
		{ apt-get update -qq && apt-get install -y -qq python3 python3-venv && rm -rf $(VENV) && python3 -m venv $(VENV); }
	$(PY) -m pip install -q "maturin[patchelf]>=1.5,<2" "numpy>=1.21" pytest pillow "control==0.10.2"
	cd python && VIRTUAL_ENV=$(abspath $(VENV)) $(abspath $(VENV))/bin/maturin develop --release --quiet

# The tests compare the module with the CLI, so the binary is built first.
python-test: python
	$(CARGO) build --release --bin heliotwist
	$(PY) -m pytest -q python/tests

bench: setup
	$(CARGO) bench

doc: setup
	$(CARGO) doc --release --no-deps

# A single-node Slurm from Debian's packages: a sweep as an array job and a dependent merge,
# compared with the unsharded run (scripts/slurm-test.sh).
slurm-test: setup
	@bash scripts/slurm-test.sh
