# heliotwist: the two commands a new user runs are `make demo` and `make test`.
# Both install missing system packages first (scripts/setup.sh) and are safe to run again.
# Everything builds with the release profile, so tests, the demo and clippy share one build.

CARGO ?= cargo
OUT ?= out

.PHONY: setup demo test lint bench doc slurm-test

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
	$(CARGO) clippy --release --all-targets -- -D warnings

test: lint
	$(CARGO) test --release

bench: setup
	$(CARGO) bench

doc: setup
	$(CARGO) doc --release --no-deps

# A single-node Slurm from Debian's packages: a sweep as an array job and a dependent merge,
# compared with the unsharded run (scripts/slurm-test.sh).
slurm-test: setup
	@bash scripts/slurm-test.sh
