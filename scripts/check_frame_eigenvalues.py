#!/usr/bin/env python3
"""Check a frame-lqg law's sampled loop with an independent control toolbox (python-control).

    pip install control==0.10.2 numpy scipy
    python3 scripts/check_frame_eigenvalues.py [--config scenarios/damping.toml] [--bin target/release/heliotwist]

From heliotwist it takes only the continuous inner-loop plant (`export-state-space --loop inner`)
and the law's own matrices (`--loop frame`: F, g, h, k and the steady Kalman gain). It
discretises the plant itself (python-control's zero-order hold), builds the frame chain of the
latency itself, closes the loop, and compares its eigenvalues with the ones heliotwist reports;
then prints each oscillatory mode's damping (s = ln z / T) below 0.2 Hz.
"""
import argparse
import json
import subprocess

import control
import numpy as np


def export(binary, config, loop):
    cmd = [binary] + (["--config", config] if config else []) + ["export-state-space", "--loop", loop]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def with_command_filter(a, b, c, cf):
    """The plant behind the law's command roll-off, built here from its documented form:
    order lags w / (s + w) in cascade from u, the plant driven by the last (python-control's
    series connection would do the same; written out so the state order is the export's)."""
    order, w = cf["order"], cf["rate_rad_s"]
    n = a.shape[0]
    lag = control.ss(-w * np.eye(1), w * np.eye(1), np.eye(1), 0)
    chain = lag
    for _ in range(order - 1):
        chain = control.series(chain, lag)
    # Check the chain's response against the closed form at one frequency.
    s = 0.1j * w
    assert abs(complex(chain(s)) - (w / (s + w)) ** order) < 1e-9
    aa = np.zeros((n + order, n + order))
    aa[:n, :n] = a
    for i in range(order):
        aa[n + i, n + i] = -w
        if i > 0:
            aa[n + i, n + i - 1] = w
    aa[:n, n + order - 1] = b[:, 0]
    bb = np.zeros((n + order, 1))
    bb[n, 0] = w
    cc = np.hstack([c, np.zeros((c.shape[0], order))])
    return aa, bb, cc


def margins(ft, gt, ht, f, g, h, k, mg, t, theirs):
    """The loop cut at the plant's input, built here (the plant with its frame chain from u to
    the readings, the law from the readings to its command w, L = -w / u), its margins by
    python-control: the balanced disk margin on a log grid with every lightly damped pole's
    frequency and half-power points, the classical margins by stability_margins."""
    ne = f.shape[0]
    imh = np.eye(ne) - mg @ h
    bc = (f - g @ k) @ mg
    ac = (f - g @ k) @ imh
    nt = ft.shape[0]
    a = np.block([[ft, np.zeros((nt, ne))], [bc @ ht, ac]])
    b = np.vstack([gt, np.zeros((ne, 1))])
    c = np.hstack([-(k @ mg) @ ht, -(k @ imh)])
    loop = control.ss(a, b, -c, 0, dt=t)
    nyq = np.pi / t
    omega = list(np.logspace(-4, np.log10(nyq), 3000))
    for p in np.linalg.eigvals(a):
        r, th = abs(p), np.angle(p)
        if th > 0 and 0.5 < r < 1 + 1e-9:
            width = max(1 - r, 1e-12)
            omega += [w / t for w in (th - width, th, th + width) if 1e-4 < w / t < nyq]
    omega = np.sort(np.array(omega))
    dm, dgm, dpm = control.disk_margins(loop, omega, skew=0.0)
    # The classical margins from python-control's frequency response on the same grid
    # (stability_margins' own grid misses resonances this narrow).
    resp = control.frequency_response(loop, omega)
    lz = np.asarray(resp.complex).ravel()
    gms, pms = [], []
    for i in range(len(omega) - 1):
        a0, a1 = lz[i], lz[i + 1]
        if np.sign(a0.imag) != np.sign(a1.imag) and a0.real + a1.real < 0:
            x = a0.imag / (a0.imag - a1.imag)
            gms.append(-20 * np.log10(abs(a0 + (a1 - a0) * x)))
        if np.sign(abs(a0) - 1) != np.sign(abs(a1) - 1):
            x = (abs(a0) - 1) / (abs(a0) - abs(a1))
            ph = 180 + np.degrees(np.angle(a0 + (a1 - a0) * x))
            pms.append(ph - 360 if ph > 180 else ph)
    gm = min(gms, key=abs) if gms else float("nan")
    pm = min(pms, key=abs) if pms else float("nan")
    print(f"disk margin {float(dm):.4f} (python-control), {theirs['disk_margin']:.4f} (heliotwist): "
          f"+-{float(dgm):.2f} dB, +-{float(dpm):.1f} deg")
    print(f"gain margin {gm:.2f} dB, phase margin {pm:.1f} deg (python-control's response); "
          f"heliotwist {theirs['gain_margin_db']:.2f} dB, {theirs['phase_margin_deg']:.1f} deg")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="scenarios/damping.toml")
    ap.add_argument("--bin", default="target/release/heliotwist")
    args = ap.parse_args()
    inner = export(args.bin, args.config, "inner")
    law = export(args.bin, args.config, "frame")
    a, b = np.array(inner["a"]), np.array(inner["b"]).reshape(-1, 1)
    stations = law["station_indices"]
    # The stations' differential twists theta_i - theta_1, built here from the state's layout.
    c = np.zeros((len(stations), a.shape[0]))
    for j, i in enumerate(stations):
        c[j, i] += 1.0
        c[j, 0] -= 1.0
    if law.get("command_filter"):
        a, b, c = with_command_filter(a, b, c, law["command_filter"])
    n = a.shape[0]
    t, m, delta = law["period_s"], law["delay_frames"], law["delay_remainder_s"]
    plant = control.ss(a, b, c, 0)
    full = control.c2d(plant, t, "zoh")
    phi, gam = np.array(full.A), np.array(full.B)
    chain = m + 1 if delta > 0 else m
    assert chain == law["chain"], (chain, law["chain"])
    # The true plant with each station's frame chain (no bias).
    s = len(stations)
    nt = n + s * chain
    ft = np.zeros((nt, nt))
    gt = np.zeros((nt, 1))
    ht = np.zeros((s, nt))
    ft[:n, :n], gt[:n] = phi, gam
    part = control.c2d(plant, t - delta, "zoh") if delta > 0 else None
    for j in range(s):
        first = n + j * chain
        if chain:
            if part is not None:
                ft[first, :n] = (c[j] @ np.array(part.A))
                gt[first] = (c[j] @ np.array(part.B))
            else:
                ft[first, :n] = c[j]
            for i in range(1, chain):
                ft[first + i, first + i - 1] = 1.0
            ht[j, first + chain - 1] = 1.0
        else:
            ht[j, :n] = c[j]
    f, g = np.array(law["f"]), np.array(law["g"])[:, None]
    h, k = np.array(law["h"]), np.array(law["k"])[None, :]
    mg = np.array(law["gain"])
    ne = f.shape[0]
    imh = np.eye(ne) - mg @ h
    # u = -k (xi + M (y - H xi)), y = H_t z
    uz = -(k @ mg) @ ht
    ue = -(k @ imh)
    top = np.hstack([ft + gt @ uz, gt @ ue])
    bot = np.hstack([f @ mg @ ht + g @ uz, f @ imh + g @ ue])
    acl = np.vstack([top, bot])
    ours = np.sort_complex(np.linalg.eigvals(acl))
    theirs = np.sort_complex(np.array([complex(*z) for z in law["closed_loop_eigenvalues_z"]]))
    d_a = np.abs(acl - np.array(law["closed_loop"])).max()
    gap = max(min(abs(z - w) for w in theirs) for z in ours)
    print(f"closed-loop matrix: largest difference {d_a:.2e}; eigenvalues: largest distance {gap:.2e}")
    print(f"spectral radius {max(abs(ours)):.6f} (python-control ZOH), {max(abs(theirs)):.6f} (heliotwist)")
    margins(ft, gt, ht, f, g, h, k, mg, t, law.get("command_margins"))
    spin = 2 * np.pi / 180.0
    modes = []
    for z in ours:
        if abs(z) < 1e-12 or z.imag <= 1e-12:
            continue
        s = np.log(z) / t
        if s.imag / (2 * np.pi) < 0.2:
            modes.append((s.imag / spin, -s.real / abs(s)))
    for freq, zeta in sorted(modes)[:12]:
        print(f"  {freq:7.3f} /rev   damping {100 * zeta:8.3f} %")


if __name__ == "__main__":
    main()
