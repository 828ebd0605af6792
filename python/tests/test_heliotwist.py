"""heliotwist from Python against the CLI (the same library through another door) and against
NumPy's own linear algebra. `make python-test` runs these; `make test` runs them after the Rust
suite, so CI does.
"""

import json
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import heliotwist as ht

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("HELIOTWIST_BIN", ROOT / "target" / "release" / "heliotwist"))


def cli(*args, cwd=None):
    out = subprocess.run(
        [str(CLI), *args], cwd=cwd, check=True, capture_output=True, text=True
    )
    return out.stdout


@pytest.fixture(scope="module")
def cli_frame(tmp_path_factory):
    """A frame the CLI rendered (10 deg collective, seed 3) with its truth, and the scenario file."""
    d = tmp_path_factory.mktemp("cli")
    (d / "s.toml").write_text("[camera]\nroll_deg = 0.03\n")
    cli(
        "--config", str(d / "s.toml"), "render", "--twist-deg", "10", "--seed", "3",
        "--out", str(d / "f.png"),
    )
    return d


def test_render_equals_the_cli_png_bit_for_bit(cli_frame):
    s = ht.Scenario.load(cli_frame / "s.toml")
    frame, truth = ht.render(s, twist_deg=10, seed=3)
    png = np.array(Image.open(cli_frame / "f.png"))
    assert frame.dtype == np.uint16 and frame.shape == (1536, 2048)
    assert frame.flags["C_CONTIGUOUS"]
    assert png.shape == frame.shape
    assert np.array_equal(png.astype(np.uint16), frame)
    cli_truth = json.loads((cli_frame / "f.json").read_text())
    assert truth["station"] == cli_truth["station"]


def test_measure_gives_the_cli_json_to_the_last_digit(cli_frame):
    s = ht.Scenario.load(cli_frame / "s.toml")
    frame, truth = ht.render(s, twist_deg=10, seed=3)
    ours = ht.measure(frame, s, all_stations=True, truth=truth)
    theirs = json.loads(
        cli(
            "--config", str(cli_frame / "s.toml"), "measure", "--json", "--all-stations",
            "--truth", str(cli_frame / "f.json"), str(cli_frame / "f.png"),
        )
    )
    assert ours == theirs
    assert ours["valid"] and abs(ours["error_deg"]) < 0.01
    for key in ("differential_twist_deg", "sigma_deg", "systematic_sigma_deg", "total_sigma_deg"):
        assert isinstance(ours[key], float)


def test_the_intensity_fit_is_a_scenario_key_and_matches_the_cli(cli_frame):
    s = ht.Scenario.load(cli_frame / "s.toml")
    s["sensing.twist_estimator"] = "intensity-fit"
    frame, truth = ht.render(s, twist_deg=10, seed=3)
    ours = ht.measure(frame, s, truth=truth)
    theirs = json.loads(
        cli(
            "--config", str(cli_frame / "s.toml"), "measure", "--json", "--estimator",
            "intensity-fit", "--truth", str(cli_frame / "f.json"), str(cli_frame / "f.png"),
        )
    )
    assert ours == theirs
    assert ours["estimator"] == "intensity-fit"
    fit = ours["estimate"]["intensity"]["fitted"]
    # At the Cramer-Rao bound (0.00139 deg): its sigma, and an error within 5 of it.
    assert 0.0013 < ours["sigma_deg"] < 0.0017
    assert abs(ours["error_deg"]) < 5 * ours["sigma_deg"]
    assert fit["pixels"] > 1000
    with pytest.raises(ValueError, match="twist_estimator"):
        s["sensing.twist_estimator"] = "pixels"


def test_an_8_bit_frame_is_read_as_the_cli_reads_an_8_bit_file(tmp_path):
    frame, _ = ht.render(None, twist_deg=5, seed=2)
    eight = (frame >> 2).astype(np.uint8)
    Image.fromarray(eight).save(tmp_path / "e.png")
    theirs = json.loads(cli("measure", "--json", str(tmp_path / "e.png")))
    assert ht.measure(eight) == theirs


def test_a_bad_key_or_value_raises_value_error_naming_it():
    s = ht.Scenario.default()
    with pytest.raises(ValueError, match="rol_deg"):
        s["camera.rol_deg"] = 0.1
    with pytest.raises(ValueError, match="camera.roll_deg.*-10 to 10"):
        s["camera.roll_deg"] = 50.0
    with pytest.raises(ValueError, match="camera.roll_deg"):
        s["camera.roll_deg"] = "a lot"
    with pytest.raises(ValueError, match="nosuch"):
        s["nosuch.key"]
    with pytest.raises(ValueError, match="sensor"):
        ht.simulate(s, sensor="laser")
    with pytest.raises(ValueError, match="drop_frames"):
        ht.simulate(s, sensor="ideal", drop_frames=0.5)
    with pytest.raises(ValueError, match="twist_deg"):
        ht.render(s, twist_deg=120)
    with pytest.raises(ValueError, match="rung angles"):
        ht.render(s, rung_angles_rad=np.zeros(3))
    # The scenario is unchanged by the refused assignments.
    assert s["camera.roll_deg"] == 0.0


def test_item_access_round_trips_through_toml():
    s = ht.Scenario.default()
    s["camera.roll_deg"] = 0.05
    s["sensing.extra_station_rungs"] = [10, 14]
    s["simulation.duration_s"] = 600  # an int for a float key
    t = ht.Scenario.from_toml(s.to_toml())
    for key in s.keys():
        assert t[key] == s[key], key
    assert t["simulation.duration_s"] == 600.0
    assert "camera.roll_deg" in s.keys()


def test_a_frame_of_the_wrong_kind_raises_type_error_not_a_crash():
    frame, _ = ht.render(None, twist_deg=0, noise=False)
    with pytest.raises(TypeError, match="C-contiguous"):
        ht.measure(frame[:, ::2])
    with pytest.raises(TypeError, match="C-contiguous"):
        ht.measure(np.asfortranarray(frame))
    with pytest.raises(TypeError, match="uint16 or uint8"):
        ht.measure(frame.astype(np.float32))
    with pytest.raises(TypeError, match="uint16 or uint8"):
        ht.measure(frame[None, :, :])
    with pytest.raises(TypeError, match="uint16 or uint8"):
        ht.measure([[1, 2], [3, 4]])
    # The wrong size is the measurement's answer, as on the CLI: not valid, with the reason.
    small = np.ascontiguousarray(frame[:100, :100])
    m = ht.measure(small)
    assert m["valid"] is False and "2048 x 1536" in m["reason"]


def test_simulate_gives_the_thesis_damping():
    r = ht.simulate(progress=False, as_dataframe=False)
    assert r["stable"] is True
    # Thesis Section 3.3: 0.0903 % first-mode damping (docs/validation.md).
    assert round(100 * r["first_mode_damping_ratio"], 4) == 0.0903
    t = r["maneuver"]["t_s"]
    assert isinstance(t, np.ndarray) and t.dtype == np.float64
    assert len(t) == len(r["maneuver"]["theta_tip_rad"]) > 1000
    theirs = json.loads(cli("simulate", "--json"))
    assert r["first_mode_damping_ratio"] == theirs["first_mode_damping_ratio"]


def test_export_state_space_gives_the_projects_eigenvalues_in_numpy():
    a, b, c, d = ht.export_state_space(loop="outer")
    assert a.shape[0] == a.shape[1] == b.shape[0] == c.shape[1]
    ours = np.sort_complex(np.linalg.eigvals(a))
    project = np.sort_complex(ht.closed_loop_eigenvalues())
    assert len(ours) == len(project)
    # Each of NumPy's eigenvalues has one of the project's within 1e-7 of its magnitude.
    for z in ours:
        assert np.min(np.abs(project - z)) <= 1e-7 * max(1.0, abs(z)), z
    (_, _, _, _), (states, inputs, outputs) = ht.export_state_space(loop="inner", names=True)
    assert states[0] == "theta_1_rad" and len(outputs) == 5 and inputs
    s = ht.Scenario.default()
    s["controller.kind"] = "frame-lqg"
    with pytest.raises(ValueError, match="frame"):
        ht.export_state_space(s, loop="outer")


def test_rung_angles_render_the_profile_they_sample():
    s = ht.Scenario.default()
    flat, _ = ht.render(s, twist_deg=0, noise=False)
    rungs = s["blade.elements"] + 1
    angles, truth = ht.render(s, rung_angles_rad=np.zeros(rungs), noise=False)
    assert np.array_equal(flat, angles)
    assert truth["twist_source"] == "state"


def test_long_calls_release_the_gil_and_report_progress():
    fractions = []
    done = {}

    def run():
        done["r"] = ht.simulate(progress=fractions.append, as_dataframe=False)

    worker = threading.Thread(target=run)
    worker.start()
    ticks = 0
    while worker.is_alive():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    # Held, the GIL would let this thread tick only before and after the call.
    assert ticks > 20, ticks
    assert done["r"]["stable"]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and len(fractions) > 20


def test_help_says_what_the_cli_says():
    assert "differential twist" in ht.measure.__doc__
    assert "all_stations" in ht.measure.__doc__
    cli_help = cli("measure", "--help")
    # The same description as the CLI's first line.
    assert cli_help.splitlines()[0].lower() in ht.measure.__doc__.lower()


def test_time_series_as_a_dataframe_when_pandas_is_installed():
    pd = pytest.importorskip("pandas")
    r = ht.simulate(duration_s=600, progress=True)
    assert isinstance(r["maneuver"], pd.DataFrame)
    assert list(r["maneuver"].columns)[:2] == ["t_s", "theta_ref_rad"]
    assert r["maneuver"]["t_s"].iloc[-1] >= 600 - 1e-9
