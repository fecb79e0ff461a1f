from typing import Any, Optional

import numpy as np
import numpy.typing as npt

from . import Config
from .core import StateSpace

VERDICTS: npt.NDArray[np.str_]

class PoleLocus:
    speed_pu: npt.NDArray[np.float64]       # (N,) p.u.
    speed_rpm: npt.NDArray[np.float64]      # (N,) mechanical r/min
    poles: npt.NDArray[np.complex128]       # (N, n) 1/s
    branch: npt.NDArray[np.int64]           # (n,)
    zeta: npt.NDArray[np.float64]           # (N, n)
    wn_rad_s: npt.NDArray[np.float64]       # (N, n) rad/s
    def to_columns(self) -> dict[str, npt.NDArray[Any]]: ...

class StabilityReport:
    unstable: npt.NDArray[np.float64]       # (k, 2) p.u.
    marginal: npt.NDArray[np.float64]
    undetermined: npt.NDArray[np.float64]
    max_real_part: float                    # 1/s
    speed_pu_at_max: float
    speed_pu: npt.NDArray[np.float64]
    grid_max_real_part: npt.NDArray[np.float64]
    @property
    def stable(self) -> bool: ...

class StabilityMap:
    speed_pu: npt.NDArray[np.float64]
    current_pu: npt.NDArray[np.float64]
    max_real_part: npt.NDArray[np.float64]  # (N, M) 1/s
    verdict_code: npt.NDArray[np.int64]
    verdict: npt.NDArray[np.str_]
    def to_columns(self) -> dict[str, npt.NDArray[Any]]: ...

def poles(config: Config, *, loop: str = "flux", model: str = "closed-loop", speed_min: Optional[float] = None,
          speed_max: Optional[float] = None, points: int = 201, current: float = 1.0, torque_sign: int = 1,
          speed_pu: Optional[npt.ArrayLike] = None) -> PoleLocus: ...
def stability(config: Config, *, loop: str = "flux", model: str = "closed-loop", speed_min: Optional[float] = None,
              speed_max: Optional[float] = None, points: int = 2001, current: float = 1.0,
              torque_sign: int = 1) -> StabilityReport: ...
def map(config: Config, *, loop: str = "flux", model: str = "closed-loop", speed_min: Optional[float] = None,
        speed_max: Optional[float] = None, speed_points: int = 101, current_min: float = 0.0,
        current_max: float = 1.5, current_points: int = 16, torque_sign: int = 1) -> StabilityMap: ...
def matrix(config: Config, *, speed: float, loop: str = "flux", model: str = "closed-loop", current: float = 1.0,
           torque_sign: int = 1) -> dict[str, Any]: ...

class Loop:
    loop: str
    speed_pu: float
    current_pu: float
    state_space: StateSpace
    def __init__(self, config: Config, *, loop: str = "speed", speed: float, current: float = 1.0,
                 torque_sign: int = 1) -> None: ...
    def frequency_response(self, w: npt.ArrayLike) -> npt.NDArray[np.complex128]: ...
    def bode(self, w: npt.ArrayLike) -> dict[str, npt.NDArray[np.float64]]: ...
    def margins(self, w_min: float = 0.1, w_max: float = 1e5, points: int = 2000) -> dict[str, Any]: ...
    def poles(self) -> npt.NDArray[np.complex128]: ...
    def open_loop_poles(self) -> npt.NDArray[np.complex128]: ...
    def to_scipy(self) -> Any: ...
    def to_control(self) -> Any: ...
