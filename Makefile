# heliotwist: the two commands a new user runs are `make demo` and `make test`.
# Both install missing system packages first (scripts/setup.sh) and are safe to run again.
# Everything builds with the release profile, so tests, the demo and clippy share one build.

CARGO ?= cargo
OUT ?= out

.PHONY: setup demo test lint bench doc

setup:
	@bash scripts/setup.sh

# The main job: the most complete pipeline that exists so far: the blade's modes and the camera's
# resolution along the span, with the camera's view of a 45 deg collective twist.
demo: setup
	$(CARGO) build --release --bin heliotwist
	@mkdir -p $(OUT)
	./target/release/heliotwist modes
	./target/release/heliotwist modes --json > $(OUT)/modes.json
	./target/release/heliotwist modes --count 4 --rrd $(OUT)/modes.rrd > /dev/null
	./target/release/heliotwist resolution --stations 10,20,52.63,100,150,200
	./target/release/heliotwist resolution --json > $(OUT)/resolution.json
	./target/release/heliotwist project --twist-deg 45 --profile collective --plot $(OUT)/camera-view-45deg.png --json > $(OUT)/project-45deg.json
	@echo "demo: wrote $(OUT)/modes.json, $(OUT)/modes.rrd, $(OUT)/resolution.json, $(OUT)/project-45deg.json, $(OUT)/camera-view-45deg.png"

lint: setup
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --all-targets -- -D warnings

test: lint
	$(CARGO) test --release

bench: setup
	$(CARGO) bench

doc: setup
	$(CARGO) doc --release --no-deps
