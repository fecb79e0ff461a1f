from typing import Any, Mapping, Optional, Sequence

from . import Config

def pmsm(config: Config, *, loop: str = "flux", params: Sequence[str] = (),
         bounds: Optional[Mapping[str, tuple[float, float]]] = None, speed_min: float = -1.0, speed_max: float = 1.0,
         points: int = 201, current_min: Optional[float] = None, current_max: Optional[float] = None,
         current_points: Optional[int] = None, torque_sign: int = 1, zeta_min: Optional[float] = 0.2,
         algorithm: str = "", global_search: bool = False, max_evals: int = 1000, seed: int = 42,
         xtol_rel: float = 1e-4, ftol_rel: float = 1e-7) -> dict[str, Any]: ...
