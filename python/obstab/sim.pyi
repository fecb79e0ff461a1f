from typing import Optional

import numpy as np
import numpy.typing as npt

from . import Config

def simulate_pmsm(config: Config, *, scenario: Optional[str] = None, scenario_file: Optional[str] = None,
                  adaptation: str = "on", t_end: float = 0.0,
                  record_every: int = 1) -> dict[str, npt.NDArray[np.float64]]: ...
def simulate_im(config: Config, *, scenario: Optional[str] = None, scenario_file: Optional[str] = None,
                t_end: float = 0.0, allow_divergence: bool = False) -> dict[str, npt.NDArray[np.float64]]: ...
