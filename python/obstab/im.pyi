from typing import Any, Optional

import numpy as np
import numpy.typing as npt

from . import Config

class ObserverPoleLoci:
    speed_rpm: npt.NDArray[np.float64]
    speed_pu: npt.NDArray[np.float64]
    observer: npt.NDArray[np.complex128]    # (N, 4) 1/s
    motor: npt.NDArray[np.complex128]       # (N, 4) 1/s
    branch: npt.NDArray[np.int64]

class StabilityMap:
    speed_rpm: npt.NDArray[np.float64]
    slip: npt.NDArray[np.float64]           # rad/s
    max_real_part: npt.NDArray[np.float64]  # (N, M) 1/s
    stable: npt.NDArray[np.int64]           # 1 stable, 0 not, -1 undetermined
    critical_condition: npt.NDArray[np.int64]
    omega_e: npt.NDArray[np.float64]
    critical_condition_agreement: float

def poles(config: Config, *, speed_rpm_min: Optional[float] = None, speed_rpm_max: Optional[float] = None,
          points: int = 73, method: Optional[str] = None, k: Optional[float] = None, zeta: Optional[float] = None,
          wn_min: Optional[float] = None) -> ObserverPoleLoci: ...
def map(config: Config, *, speed_rpm_min: Optional[float] = None, speed_rpm_max: Optional[float] = None,
        speed_points: int = 73, slip_min: Optional[float] = None, slip_max: Optional[float] = None,
        slip_points: int = 61, method: Optional[str] = None, k: Optional[float] = None,
        zeta: Optional[float] = None, wn_min: Optional[float] = None) -> StabilityMap: ...
def critical(config: Config, *, speed_rpm_min: Optional[float] = None, speed_rpm_max: Optional[float] = None,
             points: int = 73, method: Optional[str] = None, k: Optional[float] = None,
             zeta: Optional[float] = None, wn_min: Optional[float] = None) -> dict[str, npt.NDArray[np.float64]]: ...

class SpeedLoop:
    speed_rpm: float
    slip: float
    omega_r: float
    omega_e: float
    def __init__(self, config: Config, *, speed_rpm: Optional[float] = None, slip: float = 0.0,
                 method: Optional[str] = None, k: Optional[float] = None, zeta: Optional[float] = None,
                 wn_min: Optional[float] = None) -> None: ...
    def g22_response(self, w: npt.ArrayLike) -> npt.NDArray[np.complex128]: ...
    def bode(self, w: npt.ArrayLike, loop: bool = False) -> dict[str, npt.NDArray[np.float64]]: ...
    def frequency_response(self, w: npt.ArrayLike) -> npt.NDArray[np.complex128]: ...
    def margins(self, w_min: float = 0.1, w_max: float = 1e4, points: int = 400) -> dict[str, Any]: ...
    def poles(self) -> npt.NDArray[np.complex128]: ...
    def zeros(self) -> npt.NDArray[np.complex128]: ...
    def critical_frequency(self) -> float: ...
    def g22(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def loop(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def to_scipy(self, which: str = "loop") -> Any: ...
    def to_control(self, which: str = "loop") -> Any: ...
