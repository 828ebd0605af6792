"""heliotwist from Python: sense and control the twist of a heliogyro solar-sail blade with a
camera at its root.

The same library as the ``heliotwist`` command (a Rust crate, linked into this module): frames
come back as NumPy arrays, measurements and simulation reports as dictionaries with the keys the
CLI's ``--json`` prints, time series as NumPy arrays (or a pandas DataFrame when pandas is
installed).

    >>> import heliotwist as ht
    >>> s = ht.Scenario.default()
    >>> s["camera.roll_deg"] = 0.05
    >>> frame, truth = ht.render(s, twist_deg=10, seed=1)
    >>> m = ht.measure(frame, s)
    >>> m["differential_twist_deg"], m["total_sigma_deg"]

Errors: a scenario key, a value or an argument you can fix raises ``ValueError`` naming it (the
CLI's message); an array of the wrong kind raises ``TypeError``; anything else ``RuntimeError``.
Long calls release the GIL.
"""

from __future__ import annotations

import json
from typing import Any, Callable, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import Scenario

__all__ = [
    "Scenario",
    "render",
    "measure",
    "simulate",
    "export_state_space",
    "closed_loop_eigenvalues",
    "choices",
]

ScenarioLike = Optional[Scenario]


def _scenario(scenario: ScenarioLike) -> Optional[Scenario]:
    if scenario is not None and not isinstance(scenario, Scenario):
        raise TypeError(
            f"scenario must be a heliotwist.Scenario or None, got {type(scenario).__name__}"
        )
    return scenario


def choices() -> Dict[str, list]:
    """The words each choice takes: profile, sensor, pixel_filter, loop."""
    return _native.choices()


def render(
    scenario: ScenarioLike = None,
    twist_deg: float = 0.0,
    profile: str = "collective",
    seed: int = 1,
    noise: bool = True,
    rung_angles_rad: Optional[Union[Sequence[float], np.ndarray]] = None,
    pixel_filter: Optional[str] = None,
    supersample: int = 4,
) -> Tuple[np.ndarray, Dict[str, Any]]:
    """Render one synthetic frame and its ground truth (``heliotwist render``).

    scenario: a Scenario (None: the thesis's defaults).
    twist_deg: twist amplitude of a static profile (deg), -90 to 90.
    profile: the static twist profile: "collective", "cyclic" (``choices()["profile"]``).
    seed: noise seed; the same seed gives the same frame bit for bit, as the CLI's PNG.
    noise: False renders the rounded noiseless signal.
    rung_angles_rad: rung angles of the dynamics model instead of a profile: one value per rung
        of blade.elements + 1 (a NumPy array or a sequence, rad).
    pixel_filter: make the frame as a path tracer would instead: the blade on a grid of
        sub-pixels, blurred there by the PSF, each pixel reconstructed by this filter ("box",
        "blackman-harris", "mitchell", "gaussian"): a frame the measurement's pixel model did
        not assume, for checking its sigma (no stars, no fixed pattern).
    supersample: sub-pixels per pixel side for pixel_filter (1 to 16).

    Returns (frame, truth): the frame a C-contiguous uint16 array of height x width (the
    library's own buffer, not a copy), the truth the dictionary the CLI writes as FRAME.json.
    """
    angles = None
    if rung_angles_rad is not None:
        angles = [float(a) for a in np.asarray(rung_angles_rad, dtype=float).ravel()]
    frame, truth = _native.render(
        _scenario(scenario),
        float(twist_deg),
        profile,
        int(seed),
        bool(noise),
        angles,
        pixel_filter,
        int(supersample),
    )
    return frame, json.loads(truth)


def measure(
    frame: np.ndarray,
    scenario: ScenarioLike = None,
    all_stations: bool = False,
    truth: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]:
    """Measure the differential twist at the sensing station in a frame (``heliotwist measure``).

    frame: the sensor's values, a 2-D C-contiguous NumPy array of dtype uint16 (or uint8, scaled
        to the sensor's range as the CLI reads an 8-bit file), height x width of the camera.
    scenario: a Scenario (None: the thesis's defaults).
    all_stations: also measure every rung of the dynamics model in view (the twist along the
        whole span), under "stations".
    truth: the frame's ground truth (render's second value, or a FRAME.json loaded), to report
        the error.

    Returns the dictionary ``measure --json`` prints, to the last digit: "valid", "reason",
    "differential_twist_deg", "sigma_deg" (the noise's share), "systematic_sigma_deg" (the
    model's: the mount, the lens and the pixel model), "total_sigma_deg", "station_m",
    "estimator" ("edge-fit", or "intensity-fit" when the scenario's
    ``sensing.twist_estimator`` asks for it and the fit is made: at the Cramer-Rao bound),
    "estimate" (the measurement or its rejection in full), with a truth "error_deg" and
    "true_differential_twist_deg", with all_stations "stations". A frame that cannot be
    measured is "valid": False with the reason, not an exception.
    """
    true_twist = None
    if truth is not None:
        true_twist = float(truth["station"]["true_differential_twist_rad"])
    return json.loads(_native.measure(frame, _scenario(scenario), bool(all_stations), true_twist))


class _Bar:
    """A tqdm bar when tqdm is installed, else nothing."""

    def __init__(self, enabled: bool, desc: str):
        self.bar = None
        if enabled:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                return
            self.bar = tqdm(total=100, desc=desc, unit="%")

    def update(self, fraction: float) -> None:
        if self.bar is not None:
            self.bar.n = round(100 * fraction)
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _frame(columns: Dict[str, np.ndarray], as_dataframe: Optional[bool]):
    if as_dataframe is False:
        return columns
    try:
        import pandas as pd
    except ImportError:
        if as_dataframe:
            raise
        return columns
    return pd.DataFrame(columns)


def simulate(
    scenario: ScenarioLike = None,
    sensor: str = "ideal",
    seed: int = 1,
    drop_frames: float = 0.0,
    duration_s: Optional[float] = None,
    progress: Union[bool, Callable[[float], None]] = True,
    as_dataframe: Optional[bool] = None,
) -> Dict[str, Any]:
    """Closed-loop simulation of the maneuver, then a free decay that measures first-mode damping
    (``heliotwist simulate``).

    scenario: a Scenario (None: the thesis's defaults).
    sensor: the outer loop's differential-twist sensor: "ideal", "quantized", "image" (every
        camera frame rendered and measured).
    seed: image sensor: seed of the first frame.
    drop_frames: image sensor: probability that a frame is lost (0 to 1).
    duration_s: simulated maneuver time (s); default the scenario's simulation.duration_s.
    progress: True shows a tqdm bar when tqdm is installed; a callable gets the maneuver's
        fraction done (0 to 1); False shows nothing.
    as_dataframe: the time series as pandas DataFrames (None: when pandas is installed).

    Returns the report ``simulate --json`` prints (e.g. "stable",
    "first_mode_damping_ratio", "mode_damping_ratios", "settling_time_revs"), with
    "maneuver" and "free_decay": the time series (t_s, theta_1_rad, theta_tip_rad,
    differential_twist_measured_rad, current_a, ...) as NumPy arrays or DataFrames. An unstable
    loop is "stable": False with its warnings and no damping figure, not an exception.
    """
    bar = _Bar(progress is True, "simulate")
    callback = progress if callable(progress) else (bar.update if bar.bar is not None else None)
    try:
        report, maneuver, free_decay = _native.simulate_run(
            _scenario(scenario),
            sensor,
            int(seed),
            float(drop_frames),
            None if duration_s is None else float(duration_s),
            callback,
        )
    finally:
        bar.close()
    out = json.loads(report)
    out["maneuver"] = _frame(maneuver, as_dataframe)
    out["free_decay"] = _frame(free_decay, as_dataframe)
    return out


def export_state_space(
    scenario: ScenarioLike = None, loop: str = "outer", names: bool = False
):
    """The closed loop's linear model (``heliotwist export-state-space``).

    loop: "plant" (blade + actuator, input motor current), "inner" (inner loop closed, input
        theta_cmd) or "outer" (both loops closed, ideal continuous sensor, input theta_ref).
        A frame-lqg scenario is sampled at the camera's frames and has no continuous outer loop.

    Returns (A, B, C, D) as float64 NumPy arrays, which python-control's ``ss`` takes; with
    names=True, ((A, B, C, D), (states, inputs, outputs)). Outputs: theta_1, theta_station,
    thetadot_1, theta_tip and the differential twist.
    """
    matrices, labels = _native.export_state_space_of(_scenario(scenario), loop)
    abcd = tuple(matrices)
    return (abcd, labels) if names else abcd


def closed_loop_eigenvalues(scenario: ScenarioLike = None) -> np.ndarray:
    """The closed loop's eigenvalues as the project computes them (complex, rad/s): the ideal
    continuous loop; a frame law's sampled loop as its equivalent continuous eigenvalues."""
    re, im = _native.closed_loop_eigenvalues(_scenario(scenario))
    return np.asarray(re) + 1j * np.asarray(im)
