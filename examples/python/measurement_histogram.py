"""Render a dataset, measure it, and plot the error histogram against the reported sigma.

    make python && .venv/bin/pip install matplotlib
    .venv/bin/python examples/python/measurement_histogram.py [COUNT] [OUT.png]

COUNT frames (default 100) of collective twists uniform in +/-20 deg, each rendered with its own
seed and measured with no prior; prints the RMS error, the mean sigma and the share of errors
beyond 3 total sigmas, and writes the histogram of error / sigma with the unit normal over it.
"""

import sys

import numpy as np

import heliotwist as ht

count = int(sys.argv[1]) if len(sys.argv) > 1 else 100
out = sys.argv[2] if len(sys.argv) > 2 else "measurement_histogram.png"

s = ht.Scenario.default()
rng = np.random.default_rng(7)
errors, sigmas, totals = [], [], []
for k in range(count):
    frame, truth = ht.render(s, twist_deg=rng.uniform(-20, 20), seed=100 + k)
    m = ht.measure(frame, s, truth=truth)
    if not m["valid"]:
        print(f"frame {k}: {m['reason']}")
        continue
    errors.append(m["error_deg"])
    sigmas.append(m["sigma_deg"])
    totals.append(m["total_sigma_deg"])
errors, sigmas, totals = map(np.asarray, (errors, sigmas, totals))
z = errors / sigmas
print(f"{len(errors)}/{count} valid: RMS error {np.sqrt(np.mean(errors**2)):.4f} deg, "
      f"mean sigma {sigmas.mean():.4f} deg, z-score variance {np.var(z):.3f}, "
      f"beyond 3 total sigmas: {np.mean(np.abs(errors) > 3 * totals):.1%}")

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(6, 4))
ax.hist(z, bins=30, density=True, label="error / sigma")
x = np.linspace(-4, 4, 200)
ax.plot(x, np.exp(-0.5 * x**2) / np.sqrt(2 * np.pi), label="unit normal")
ax.set_xlabel("error / reported sigma")
ax.set_ylabel("density")
ax.set_title(f"{len(errors)} frames, RMS {np.sqrt(np.mean(errors**2)):.4f} deg")
ax.legend()
fig.tight_layout()
fig.savefig(out, dpi=120)
print(f"wrote {out}")
