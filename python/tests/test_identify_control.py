"""`heliotwist identify` against an independent ERA: python-control's `eigensys_realization`, on
the same record (scripts/check_identify_era.py). Issue 33's goal: frequencies within 0.1 % and
damping ratios within 10 % of the blade's eigenvalues. A 400 s record of the lab blade keeps the
test short (the full 17 minutes: docs/validation/blade.md)."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("HELIOTWIST_BIN", ROOT / "target" / "release" / "heliotwist"))


def test_python_control_era_finds_the_lab_blades_modes():
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "check_identify_era.py"),
         "--config", str(ROOT / "scenarios" / "lab-hanging-blade.toml"),
         "--bin", str(CLI), "--duration", "400", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    modes = json.loads(out)["modes"]
    assert len(modes) == 2
    for m in modes:
        assert abs(m["control_vs_truth_freq"]) < 1e-3, m
        assert abs(m["control_vs_truth_zeta"]) < 0.10, m
        assert abs(m["control_vs_heliotwist_freq"]) < 1e-3, m
        assert abs(m["control_vs_heliotwist_zeta"]) < 0.10, m
