# heliotwist: the two commands a new user runs are `make demo` and `make test`.
# Both install missing system packages first (scripts/setup.sh) and are safe to run again.
# Everything builds with the release profile, so tests, the demo and clippy share one build.

CARGO ?= cargo
OUT ?= out

.PHONY: setup demo test lint bench doc

setup:
	@bash scripts/setup.sh

# The main job: the most complete pipeline that exists so far: the blade's modes, the closed loops
# with ideal and quantised sensing, the camera's resolution, and a rendered frame measured by the
# OpenCV pipeline (image sensing in the loop is the next issue).
demo: setup
	$(CARGO) build --release --bin heliotwist
	@mkdir -p $(OUT)
	./target/release/heliotwist modes
	./target/release/heliotwist modes --json > $(OUT)/modes.json
	./target/release/heliotwist modes --count 4 --rrd $(OUT)/modes.rrd > /dev/null
	./target/release/heliotwist resolution --stations 10,20,52.63,100,150,200
	./target/release/heliotwist resolution --json > $(OUT)/resolution.json
	./target/release/heliotwist project --twist-deg 45 --profile collective --plot $(OUT)/camera-view-45deg.png --json > $(OUT)/project-45deg.json
	./target/release/heliotwist simulate --inner-only
	./target/release/heliotwist simulate --plot $(OUT)/plots-ideal --json > $(OUT)/simulate-ideal.json
	./target/release/heliotwist simulate --sensor quantized --json > $(OUT)/simulate-quantized.json
	./target/release/heliotwist analyze --loop outer --plot $(OUT)/plots-loops > $(OUT)/analyze-outer.txt
	./target/release/heliotwist render --twist-deg 20 --profile collective --seed 1 --out $(OUT)/frame.png --preview $(OUT)/frame-preview.png
	./target/release/heliotwist measure $(OUT)/frame.png --truth $(OUT)/frame.json
	./target/release/heliotwist resolution --measured --count 200 | tail -1
	@echo "demo: results in $(OUT)/ (modes, resolution, simulations, loop plots, a frame, its truth and its measurement)"

lint: setup
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --all-targets -- -D warnings

test: lint
	$(CARGO) test --release

bench: setup
	$(CARGO) bench

doc: setup
	$(CARGO) doc --release --no-deps
