#!/usr/bin/env python3
"""Check `heliotwist identify` with an independent implementation: python-control's ERA.

    pip install control==0.10.2 numpy scipy
    python3 scripts/check_identify_era.py [--config scenarios/lab-hanging-blade.toml]
        [--bin target/release/heliotwist] [--duration 1020] [--order 4] [--json]

heliotwist makes one record of the scenario's free decay (`identify --write-series`) and
identifies it (its ERA and its weighted fit). This script reads the same CSV and hands the
channels to python-control's `eigensys_realization` (Juang and Pappa's ERA, written by the
python-control authors), takes the discrete poles of the realization of `--order` states,
s = ln(z) / dt, and compares each mode's natural frequency |s| / 2 pi and damping -Re(s) / |s|
with heliotwist's fit and with the truth heliotwist reports (the eigenvalues of the blade's state
matrix). A free decay from a state x0 is the impulse response of (A, x0, C), so it is ERA's
input as it is.
"""
import argparse
import csv
import json
import subprocess
import tempfile
from pathlib import Path

import control
import numpy as np


def read_record(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    t = np.array([float(r[0]) for r in data])
    cols = [i for i, h in enumerate(header) if h != "t_s" and not h.endswith("_sigma")]
    y = np.array([[float(r[i]) if r[i] else np.nan for r in data] for i in cols])
    return t, y, [header[i] for i in cols]


def era_modes(t, y, order, rows):
    dt = t[1] - t[0]
    p, n = y.shape
    yy = y.reshape(p, 1, n)
    sysd, _ = control.eigensys_realization(yy, order, m=rows, n=n - rows - 2, dt=dt)
    s = np.log(np.linalg.eigvals(sysd.A).astype(complex)) / dt
    s = s[s.imag > 0]
    modes = sorted((abs(z) / (2 * np.pi), -z.real / abs(z)) for z in s)
    return modes


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="scenarios/lab-hanging-blade.toml")
    ap.add_argument("--bin", default="target/release/heliotwist")
    ap.add_argument("--duration", type=float, default=1020.0)
    ap.add_argument("--order", type=int, default=4)
    ap.add_argument("--rows", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run(
            [a.bin, "--config", a.config, "identify", "--duration", str(a.duration),
             "--seed", str(a.seed), "--write-series", d, "--json"],
            check=True, capture_output=True, text=True).stdout
        ours = json.loads(out)
        t, y, names = read_record(Path(d) / "record_000.csv")
    theirs = era_modes(t, y, a.order, a.rows)
    rows = []
    for m in ours["modes"]:
        f, z = m["freq_hz"], m["damping_ratio"]
        tf, tz = m["truth"]["freq_hz"], m["truth"]["damping_ratio"]
        pf, pz = min(theirs, key=lambda q: abs(q[0] / f - 1))
        rows.append({
            "truth_hz": tf, "truth_zeta": tz,
            "heliotwist_hz": f, "heliotwist_zeta": z,
            "python_control_hz": pf, "python_control_zeta": pz,
            "control_vs_truth_freq": pf / tf - 1, "control_vs_truth_zeta": pz / tz - 1,
            "control_vs_heliotwist_freq": pf / f - 1, "control_vs_heliotwist_zeta": pz / z - 1,
        })
    if a.json:
        print(json.dumps({"channels": names, "order": a.order, "modes": rows}, indent=2))
        return
    print(f"channels {', '.join(names)}; python-control ERA of order {a.order}, {a.rows} block rows")
    print("mode |   truth Hz    zeta %   | heliotwist Hz  zeta %   | python-control Hz  zeta %  | control vs truth f, zeta")
    for k, r in enumerate(rows):
        print(f"{k + 1:>4} | {r['truth_hz']:>10.6f} {100 * r['truth_zeta']:>9.5f} | "
              f"{r['heliotwist_hz']:>10.6f} {100 * r['heliotwist_zeta']:>9.5f} | "
              f"{r['python_control_hz']:>14.6f} {100 * r['python_control_zeta']:>9.5f} | "
              f"{100 * r['control_vs_truth_freq']:+.4f} %, {100 * r['control_vs_truth_zeta']:+.2f} %")


if __name__ == "__main__":
    main()
