"""Run the thesis's closed loop and check its eigenvalues with python-control.

    make python && .venv/bin/pip install control
    .venv/bin/python examples/python/simulate_and_check_eigenvalues.py

Simulates the default scenario (Smith's loop, ideal sensor), prints the free decay's first-mode
damping (the thesis: 0.0903 %), then builds python-control's state-space system from
export_state_space's (A, B, C, D) and compares its poles and the first mode's damping with the
project's own eigenvalues.
"""

import numpy as np

import control

import heliotwist as ht

s = ht.Scenario.default()
r = ht.simulate(s, progress=True, as_dataframe=False)
print(f"stable: {r['stable']}, first-mode damping (free decay) {100 * r['first_mode_damping_ratio']:.4f} %")

a, b, c, d = ht.export_state_space(s, loop="outer")
system = control.ss(a, b, c, d)
poles = np.sort_complex(control.poles(system))
ours = np.sort_complex(ht.closed_loop_eigenvalues(s))
worst = max(np.min(np.abs(ours - p)) / max(1.0, abs(p)) for p in poles)
first = min((p for p in poles if p.imag > 1e-4), key=lambda p: p.imag)
print(f"{len(poles)} poles; largest relative distance to the project's eigenvalues {worst:.1e}")
print(f"first mode {first.imag:.5f} rad/s, damping {100 * -first.real / abs(first):.4f} % (python-control)")
