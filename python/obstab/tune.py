"""Observer tuning with NLopt (``obstab tune pmsm``)."""

import math

from . import _obstab

__all__ = ["pmsm"]


def pmsm(config, *, loop="flux", params=(), bounds=None, speed_min=-1.0, speed_max=1.0, points=201,
         current_min=None, current_max=None, current_points=None, torque_sign=1, zeta_min=0.2, algorithm="",
         global_search=False, max_evals=1000, seed=42, xtol_rel=1e-4, ftol_rel=1e-7):
    """Tune the PMSM flux-loop (38) or resistance-loop (39) gains: minimise the worst spectral
    abscissa (1/s) over the speed (p.u.) x current (p.u.) grid, subject to min damping >= zeta_min
    (None: no constraint).

    params: names among alpha_fo_pu, k_psi_pu, alpha_i_pu, alpha_R_pu (default: the loop's pair);
    bounds: {name: (lo, hi)} (p.u.). Returns a dict: params (tuned values), objective,
    baseline (the configuration's values) and baseline_objective, feasible, usable, algorithm,
    nlopt_result, message, evaluations, worst_speed_pu, worst_current_pu, min_damping, and config
    (the configuration with the tuned values). The GIL is released while it runs.
    """
    if zeta_min is not None and isinstance(zeta_min, float) and math.isnan(zeta_min):
        zeta_min = None
    return _obstab.tune._pmsm(config, loop, list(params), dict(bounds or {}), float(speed_min), float(speed_max),
                              int(points), current_min, current_max, current_points, int(torque_sign), zeta_min,
                              algorithm, bool(global_search), int(max_evals), int(seed), float(xtol_rel),
                              float(ftol_rel))
