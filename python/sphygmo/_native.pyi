"""Type stubs of ``sphygmo._native``, the compiled binding (PyO3). The public API is in ``sphygmo``,
``sphygmo.analysis`` and ``sphygmo.library``; these are the functions they call. Structured results are JSON text,
waveforms float64 numpy arrays. Units: mmHg, ml, ml/s, bpm, PRU, s, cm."""

from os import PathLike
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
DYN_CM2_PER_MMHG: float

_Path = Union[str, "PathLike[str]"]
_F64 = npt.NDArray[np.float64]

class Network:
    @staticmethod
    def standard() -> Network: ...
    @staticmethod
    def from_toml(text: str) -> Network: ...
    @staticmethod
    def from_toml_bytes(bytes: bytes) -> Network: ...
    @staticmethod
    def from_json(text: str) -> Network: ...
    @staticmethod
    def from_openbf(path: _Path, inlet: Optional[_Path] = None) -> Network: ...
    @property
    def name(self) -> str: ...
    @property
    def sites(self) -> List[str]: ...
    @property
    def content_hash(self) -> str: ...
    @property
    def peripheral_resistance_pru(self) -> float: ...
    @property
    def nodes(self) -> int: ...
    def to_toml(self) -> str: ...
    def to_json(self) -> str: ...
    def parameter_table(self) -> List[Tuple[str, str, float, float, float, str]]: ...
    def simulate(
        self,
        parameters: Sequence[Tuple[str, float]],
        *,
        friction: Optional[str] = None,
        wall: Optional[str] = None,
        beats: int = 40,
        tolerance: float = 0.005,
        cfl: float = 0.9,
        reduced: bool = False,
        probes: Sequence[Tuple[int, float]] = ...,
        allow_unconverged: bool = False,
    ) -> Tuple[str, Dict[str, object]]: ...

class LibraryFolder:
    @property
    def path(self) -> str: ...
    def write_run(self, run_json: str) -> None: ...
    def build_native(self, network: Network, points_json: str, threads: int) -> int: ...

def sampling(time_s: _F64) -> Tuple[float, float]: ...
def features(pressure: _F64, dt: float, check_mmhg: bool = True) -> str: ...
def impedance(pressure: _F64, flow: _F64, dt: float, harmonics: int = 15) -> str: ...
def separate(
    pressure: _F64, flow: _F64, dt: float, z0: Optional[float] = None, upstroke_fraction: float = 0.5
) -> Tuple[str, _F64, _F64, _F64, _F64]: ...
def pwv(proximal: _F64, distal: _F64, dt: float, distance_cm: float) -> str: ...
def parameter_limits() -> List[Tuple[str, str, float, float, str]]: ...
def column_prefix(name: str) -> str: ...
def library_plan(
    network: Network,
    *,
    grid: int = 4,
    map_range: Tuple[float, float] = (50.0, 90.0),
    co_range: Tuple[float, float] = (50.0, 110.0),
    axes: Sequence[Tuple[str, float, float]] = ...,
    friction: Optional[str] = None,
    wall: Optional[str] = None,
    tolerance: float = 0.001,
    beats: int = 40,
    cfl: float = 0.9,
    threads: int = 1,
) -> str: ...
def library_begin(dir: _Path, header_json: str) -> Tuple[LibraryFolder, str, List[str]]: ...
def library_run_point(network_json: str, header_json: str, point_json: str) -> str: ...
def library_open(dir: _Path) -> Tuple[str, str, List[str]]: ...
def library_completeness_json(dir: _Path) -> str: ...
def estimate_from(
    dir: _Path,
    network: Network,
    pressure: _F64,
    dt: float,
    *,
    site: str = "radial",
    fixed: Sequence[Tuple[str, float]] = ...,
    features: Optional[Sequence[str]] = None,
    starts: int = 6,
    wave_speed_cm_s: Optional[float] = None,
    height_cm: Optional[float] = None,
) -> str: ...
