"""Time-domain simulation of the sensorless drives (``obstab simulate pmsm|im``).

Results are column dicts of numpy arrays (``pandas.DataFrame(result)`` makes a table), in the
program's column order and units (SI; electrical rad/s and rad; IM speeds in r/min).
"""

from . import _obstab
from ._errors import ComputationError

__all__ = ["simulate_pmsm", "simulate_im"]


def simulate_pmsm(config, *, scenario=None, scenario_file=None, adaptation="on", t_end=0.0, record_every=1):
    """The sensorless PMSM drive of paper 001 (``obstab simulate pmsm``).

    scenario: an embedded scenario (default ``"resistance-adaptation"``) or scenario_file: a TOML
    scenario; adaptation ``"on"``/``"off"`` (parameter adaptation (18), (19)); t_end (s, 0 = the
    scenario's); record_every: every n-th sample. Columns t, omega_m, omega_m_est, omega_m_ref,
    theta_m_err, T_L, T_e, T_e_est, psi_pm, psi_pm_est, R_s, R_s_est, eps, omega_eps, i_d, i_q.
    Raises ComputationError when the simulation diverges. The GIL is released while it runs.
    """
    if adaptation not in ("on", "off"):
        from ._errors import InputError
        raise InputError(f"adaptation = {adaptation}: must be on or off", "adaptation", str(adaptation),
                         "must be on or off")
    return _obstab.sim._pmsm(config, scenario, scenario_file, adaptation == "on", float(t_end), int(record_every))


def simulate_im(config, *, scenario=None, scenario_file=None, t_end=0.0, allow_divergence=False):
    """The sensorless induction-motor drive of paper 002 (``obstab simulate im``).

    scenario: default ``"steady-1800"``; columns t, speed_rpm, speed_rpm_est, speed_rpm_ref, T_L,
    T_e, i_ds, i_qs, i_ds_est, i_qs_est, rotor_flux, rotor_flux_est, current_error. A diverged run
    (speed estimate lost) raises ComputationError unless allow_divergence (the series up to there).
    """
    columns, diverged, message = _obstab.sim._im(config, scenario, scenario_file, float(t_end))
    if diverged and not allow_divergence:
        raise ComputationError("simulate im: " + message)
    return columns
