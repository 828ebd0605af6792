"""What `measure` costs from Python on a NumPy frame, against the Rust call.

    make python && .venv/bin/python examples/python/measure_timing.py
    cargo bench --bench measure -- measure_report_json     # the Rust side of the same work

The frame is the bench's (the default scene, 20 deg collective, seed 9). Prints the median and
the quartiles of COUNT calls (default 50) of heliotwist.measure with no prior: the frame's copy
into the library, the measurement (the whole-region search first), its report as JSON and the
dictionary.
"""

import sys
import time

import numpy as np

import heliotwist as ht

count = int(sys.argv[1]) if len(sys.argv) > 1 else 50
frame, _ = ht.render(None, twist_deg=20, profile="collective", seed=9)
ht.measure(frame)  # warm
times = []
for _ in range(count):
    t0 = time.perf_counter()
    ht.measure(frame)
    times.append(time.perf_counter() - t0)
q = np.percentile(np.asarray(times) * 1e3, [25, 50, 75])
print(f"heliotwist.measure on a NumPy frame: median {q[1]:.2f} ms (quartiles {q[0]:.2f} - {q[2]:.2f} ms, {count} calls)")
