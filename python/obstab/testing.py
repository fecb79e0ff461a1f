"""Stability requirements for pytest suites: the predicates of obstab/testing.hpp.

Each ``check_*`` returns a :class:`CheckResult` (``ok``, ``message``; truthy when it holds); each
``assert_*`` raises ``AssertionError`` with the same message as the C++ predicate when it does
not hold. Bad arguments raise :class:`obstab.InputError`, never a failed requirement. A range is
``(lo, hi)`` sampled at ``points`` evenly spaced values, ends included. Units: PMSM speeds in
p.u., IM speeds in mechanical r/min, slips and frequencies in electrical rad/s, margins in deg
and dB, sigma (``margin``) in 1/s.

    import obstab, obstab.testing as ot
    cfg = obstab.Config.defaults()
    ot.assert_pmsm_loop_stable(cfg, speed_pu=(0.05, 1), margin=1.0)
"""

from typing import NamedTuple

from . import _obstab

_t = _obstab.testing

__all__ = ["CheckResult", "check_pmsm_loop_stable", "assert_pmsm_loop_stable", "check_pmsm_damping_at_least",
           "assert_pmsm_damping_at_least", "check_pmsm_phase_margin_at_least", "assert_pmsm_phase_margin_at_least",
           "check_pmsm_gain_margin_at_least", "assert_pmsm_gain_margin_at_least", "check_im_phase_margin_at_least",
           "assert_im_phase_margin_at_least", "check_im_critical_frequency_zero", "assert_im_critical_frequency_zero",
           "check_im_map_stable", "assert_im_map_stable"]


class CheckResult(NamedTuple):
    """The outcome of one requirement: ok, and the message saying what was required and, when it
    does not hold, where and by how much it fails."""

    ok: bool
    message: str

    def __bool__(self):
        return self.ok


def _range(r, name):
    try:
        lo, hi = r
    except (TypeError, ValueError):
        from ._errors import InputError
        raise InputError(f"{name} = {r!r}: must be a pair (lo, hi)", name, repr(r), "must be a pair (lo, hi)")
    return float(lo), float(hi)


def _assert(result):
    if not result.ok:
        raise AssertionError(result.message)


def check_pmsm_loop_stable(config, speed_pu=(-1.0, 1.0), margin=0.0, *, points=101, loop="flux", current=1.0,
                           torque_sign=1):
    """Every eigenvalue of (38) (loop="flux") or (39) ("resistance") has Re <= -margin (1/s) at
    every speed of speed_pu (p.u.); ends of failing intervals refined by bisection."""
    lo, hi = _range(speed_pu, "speed_pu")
    return CheckResult(*_t._pmsm_loop_stable(config, loop, float(current), int(torque_sign), lo, hi, int(points),
                                             float(margin)))


def assert_pmsm_loop_stable(config, speed_pu=(-1.0, 1.0), margin=0.0, **kw):
    """AssertionError unless :func:`check_pmsm_loop_stable` holds."""
    _assert(check_pmsm_loop_stable(config, speed_pu, margin, **kw))


def check_pmsm_damping_at_least(config, zeta_min, speed_pu=(-1.0, 1.0), *, points=101, loop="flux", current=1.0,
                                torque_sign=1):
    """Every eigenvalue of (38)/(39) has damping -Re/|p| >= zeta_min at every grid speed (p.u.)."""
    lo, hi = _range(speed_pu, "speed_pu")
    return CheckResult(*_t._pmsm_damping_at_least(config, loop, float(current), int(torque_sign), lo, hi,
                                                  int(points), float(zeta_min)))


def assert_pmsm_damping_at_least(config, zeta_min, speed_pu=(-1.0, 1.0), **kw):
    """AssertionError unless :func:`check_pmsm_damping_at_least` holds."""
    _assert(check_pmsm_damping_at_least(config, zeta_min, speed_pu, **kw))


def _pmsm_margin(kind, config, minimum, speed_pu, points, loop, current, torque_sign, band):
    lo, hi = _range(speed_pu, "speed_pu")
    w_min, w_max, w_points = band
    return CheckResult(*_t._pmsm_margin_at_least(config, kind, loop, float(current), int(torque_sign), lo, hi,
                                                 int(points), float(minimum), float(w_min), float(w_max),
                                                 int(w_points)))


def check_pmsm_phase_margin_at_least(config, pm_min_deg, speed_pu=(-1.0, 1.0), *, loop="speed", points=101,
                                     current=1.0, torque_sign=1, band=(0.1, 1e5, 2000)):
    """The loop broken at `loop` ("speed", "flux", "resistance") has phase margin >= pm_min_deg
    (the smallest over all gain crossovers in band = (w_min, w_max, points), rad/s) and a stable
    closed loop at every grid speed (p.u.)."""
    return _pmsm_margin("phase", config, pm_min_deg, speed_pu, points, loop, current, torque_sign, band)


def assert_pmsm_phase_margin_at_least(config, pm_min_deg, speed_pu=(-1.0, 1.0), **kw):
    """AssertionError unless :func:`check_pmsm_phase_margin_at_least` holds."""
    _assert(check_pmsm_phase_margin_at_least(config, pm_min_deg, speed_pu, **kw))


def check_pmsm_gain_margin_at_least(config, gm_min_db, speed_pu=(-1.0, 1.0), *, loop="speed", points=101,
                                    current=1.0, torque_sign=1, band=(0.1, 1e5, 2000)):
    """As :func:`check_pmsm_phase_margin_at_least` for the gain margin (dB) over the phase crossovers."""
    return _pmsm_margin("gain", config, gm_min_db, speed_pu, points, loop, current, torque_sign, band)


def assert_pmsm_gain_margin_at_least(config, gm_min_db, speed_pu=(-1.0, 1.0), **kw):
    """AssertionError unless :func:`check_pmsm_gain_margin_at_least` holds."""
    _assert(check_pmsm_gain_margin_at_least(config, gm_min_db, speed_pu, **kw))


def check_im_phase_margin_at_least(config, pm_min_deg, speed_rpm=(-1800.0, 1800.0), *, points=101, slip=0.0,
                                   band=(0.1, 1e5, 2000)):
    """The speed loop L(s) of (10) has phase margin >= pm_min_deg at every grid speed (r/min) for
    the slip (rad/s); a speed without gain crossover in band has an infinite margin."""
    lo, hi = _range(speed_rpm, "speed_rpm")
    w_min, w_max, w_points = band
    return CheckResult(*_t._im_phase_margin_at_least(config, lo, hi, int(points), float(pm_min_deg), float(slip),
                                                     float(w_min), float(w_max), int(w_points)))


def assert_im_phase_margin_at_least(config, pm_min_deg, speed_rpm=(-1800.0, 1800.0), **kw):
    """AssertionError unless :func:`check_im_phase_margin_at_least` holds."""
    _assert(check_im_phase_margin_at_least(config, pm_min_deg, speed_rpm, **kw))


def check_im_critical_frequency_zero(config, speed_rpm=(-1800.0, 1800.0), *, points=101, tolerance=1e-9):
    """|w_c| of (14) <= tolerance (rad/s) at every grid speed (r/min)."""
    lo, hi = _range(speed_rpm, "speed_rpm")
    return CheckResult(*_t._im_critical_frequency_zero(config, lo, hi, int(points), float(tolerance)))


def assert_im_critical_frequency_zero(config, speed_rpm=(-1800.0, 1800.0), **kw):
    """AssertionError unless :func:`check_im_critical_frequency_zero` holds."""
    _assert(check_im_critical_frequency_zero(config, speed_rpm, **kw))


def check_im_map_stable(config, speed_rpm=(-1800.0, 1800.0), slip=(-30.0, 30.0), *, points=37, slip_points=13,
                        marginal_tolerance=1e-9):
    """The closed speed loop (10) is stable (not marginal) at every point of the speed (r/min) x
    slip (rad/s) grid."""
    lo, hi = _range(speed_rpm, "speed_rpm")
    slo, shi = _range(slip, "slip")
    return CheckResult(*_t._im_map_stable(config, lo, hi, int(points), slo, shi, int(slip_points),
                                          float(marginal_tolerance)))


def assert_im_map_stable(config, speed_rpm=(-1800.0, 1800.0), slip=(-30.0, 30.0), **kw):
    """AssertionError unless :func:`check_im_map_stable` holds."""
    _assert(check_im_map_stable(config, speed_rpm, slip, **kw))
