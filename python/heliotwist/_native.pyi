"""Type stubs of the extension module heliotwist._native (python/src/lib.rs). Use the package's
functions (heliotwist.render, measure, simulate, ...), which wrap these."""

from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

class Scenario:
    """A scenario: the thesis's by default, or a TOML file's; values by dotted key
    (``s["camera.roll_deg"] = 0.05``), checked as a scenario file's are (ValueError naming the
    key, the value and what is allowed)."""

    @staticmethod
    def default() -> "Scenario": ...
    @staticmethod
    def load(path: str) -> "Scenario": ...
    @staticmethod
    def from_toml(text: str) -> "Scenario": ...
    def to_toml(self) -> str: ...
    def keys(self) -> List[str]: ...
    def __getitem__(self, key: str) -> Any: ...
    def __setitem__(self, key: str, value: Any) -> None: ...

def render(
    scenario: Optional[Scenario],
    twist_deg: float,
    profile: str,
    seed: int,
    noise: bool,
    rung_angles_rad: Optional[List[float]],
    pixel_filter: Optional[str],
    supersample: int,
) -> Tuple[npt.NDArray[np.uint16], str]: ...
def measure(
    frame: npt.NDArray[Any],
    scenario: Optional[Scenario],
    all_stations: bool,
    true_twist_rad: Optional[float],
) -> str: ...
def simulate_run(
    scenario: Optional[Scenario],
    sensor: str,
    seed: int,
    drop_frames: float,
    duration_s: Optional[float],
    progress: Optional[Callable[[float], None]],
) -> Tuple[str, Dict[str, npt.NDArray[np.float64]], Dict[str, npt.NDArray[np.float64]]]: ...
def export_state_space_of(
    scenario: Optional[Scenario], loop_kind: str
) -> Tuple[List[npt.NDArray[np.float64]], Tuple[List[str], List[str], List[str]]]: ...
def closed_loop_eigenvalues(scenario: Optional[Scenario]) -> Tuple[List[float], List[float]]: ...
def choices() -> Dict[str, List[str]]: ...
