# heliotwist: the two commands a new user runs are `make demo` and `make test`.
# Both install missing system packages first (scripts/setup.sh) and are safe to run again.
# Everything builds with the release profile, so tests, the demo and clippy share one build.

CARGO ?= cargo
OUT ?= out

.PHONY: setup demo test lint bench doc

setup:
	@bash scripts/setup.sh

# The main job: the most complete pipeline that exists so far (the blade's modes report).
demo: setup
	$(CARGO) build --release --bin heliotwist
	@mkdir -p $(OUT)
	./target/release/heliotwist modes
	./target/release/heliotwist modes --json > $(OUT)/modes.json
	./target/release/heliotwist modes --count 4 --rrd $(OUT)/modes.rrd > /dev/null
	@echo "demo: wrote $(OUT)/modes.json and $(OUT)/modes.rrd"

lint: setup
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --all-targets -- -D warnings

test: lint
	$(CARGO) test --release

bench: setup
	$(CARGO) bench

doc: setup
	$(CARGO) doc --release --no-deps
