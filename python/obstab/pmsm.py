"""PMSM adaptive observer with parameter adaptation (paper 001): the ``obstab pmsm`` commands.

Every function takes an :class:`obstab.Config` first and the program's options as keywords
(``--speed-min`` -> ``speed_min``). Speeds are in p.u. of the rated electrical speed
(omega_B = 2 pi f_N), currents in p.u. of I_B (magnitude on the MTPA locus), eigenvalues and
real parts in 1/s, frequencies in rad/s. ``loop``: ``"flux"`` (speed + PM-flux adaptation, (38))
or ``"resistance"`` (speed + R_s adaptation with HF injection, (39)); ``model``:
``"closed-loop"`` or ``"speed-only"`` (the first four states of (38)).
"""

import numpy as np

from . import _obstab
from .core import to_control, to_scipy

_p = _obstab.pmsm

__all__ = ["poles", "stability", "map", "matrix", "Loop", "PoleLocus", "StabilityReport", "StabilityMap",
           "VERDICTS"]

#: verdict names by code (``StabilityMap.verdict_code``)
VERDICTS = np.array(["stable", "marginal", "unstable", "undetermined"])


class PoleLocus:
    """Eigenvalue loci against speed.

    Attributes (numpy arrays): ``speed_pu`` (N,), ``speed_rpm`` (N,, mechanical r/min),
    ``poles`` (N, n) complex (1/s; column k is branch k, matched between neighbouring speeds),
    ``branch`` (n,) int, ``zeta`` (N, n) (-re/|p|; -1 at p = 0), ``wn_rad_s`` (N, n) (|p|).
    """

    def __init__(self, d):
        self.speed_pu = d["speed_pu"]
        self.speed_rpm = d["speed_rpm"]
        self.poles = d["poles"]
        self.branch = d["branch"]
        self.zeta = d["zeta"]
        self.wn_rad_s = d["wn_rad_s"]

    def to_columns(self):
        """The program's CSV columns (one row per speed and branch) as a dict of numpy arrays."""
        n, b = self.poles.shape
        return {
            "speed_pu": np.repeat(self.speed_pu, b),
            "branch": np.tile(self.branch, n),
            "re": self.poles.real.ravel(),
            "im": self.poles.imag.ravel(),
            "zeta": self.zeta.ravel(),
            "wn_rad_s": self.wn_rad_s.ravel(),
            "speed_rpm": np.repeat(self.speed_rpm, b),
        }

    def __repr__(self):
        return f"<PoleLocus: {self.poles.shape[0]} speeds x {self.poles.shape[1]} branches>"


class StabilityReport:
    """Unstable and marginal speed intervals.

    ``unstable``, ``marginal``, ``undetermined``: (k, 2) arrays of [lo, hi] (p.u.; ends refined by
    bisection to analysis.boundary_tolerance); ``max_real_part`` (1/s) and ``speed_pu_at_max``;
    ``speed_pu`` and ``grid_max_real_part`` (the spectral abscissa at each grid speed, 1/s).
    ``stable`` is True when no interval is unstable, marginal or undetermined.
    """

    def __init__(self, d):
        self.__dict__.update(d)

    @property
    def stable(self):
        return len(self.unstable) == 0 and len(self.marginal) == 0 and len(self.undetermined) == 0

    def __repr__(self):
        return (f"<StabilityReport: unstable {self.unstable.tolist()}, marginal {self.marginal.tolist()}, "
                f"max_real_part {self.max_real_part:.6g} 1/s>")


class StabilityMap:
    """Spectral abscissa over a speed (rows) x current (columns) grid.

    ``speed_pu`` (N,), ``current_pu`` (M,), ``max_real_part`` (N, M) (1/s), ``verdict_code`` (N, M)
    int (index into ``VERDICTS``), ``verdict`` (N, M) str.
    """

    def __init__(self, d):
        self.speed_pu = d["speed_pu"]
        self.current_pu = d["current_pu"]
        self.max_real_part = d["max_real_part"]
        self.verdict_code = d["verdict_code"].reshape(self.max_real_part.shape)
        self.verdict = VERDICTS[self.verdict_code]

    def to_columns(self):
        """The program's CSV columns (speed-major) as a dict of numpy arrays."""
        n, m = self.max_real_part.shape
        return {"speed_pu": np.repeat(self.speed_pu, m), "current_pu": np.tile(self.current_pu, n),
                "max_real_part": self.max_real_part.ravel(), "verdict": self.verdict.ravel()}

    def __repr__(self):
        n, m = self.max_real_part.shape
        return f"<StabilityMap: {n} speeds x {m} currents, {int((self.verdict_code != 0).sum())} not stable>"


def poles(config, *, loop="flux", model="closed-loop", speed_min=None, speed_max=None, points=201,
          current=1.0, torque_sign=1, speed_pu=None):
    """Eigenvalue loci of (38) or (39) against speed (``obstab pmsm poles``; Fig. 5).

    speed_min, speed_max: ends of the grid (p.u.; default -1 .. 1 for flux, -omega_delta_pu ..
    omega_delta_pu for resistance), points: grid size; or speed_pu: any strictly increasing grid
    (p.u.). current: stator-current magnitude (p.u. of I_B, >= 0); torque_sign: 1 or -1.
    Returns a :class:`PoleLocus`. The GIL is released during the sweep.
    """
    return PoleLocus(_p._poles(config, loop, model, speed_min, speed_max, points, current, torque_sign,
                               None if speed_pu is None else np.asarray(speed_pu, dtype=float)))


def stability(config, *, loop="flux", model="closed-loop", speed_min=None, speed_max=None, points=2001,
              current=1.0, torque_sign=1):
    """Unstable and marginal speed intervals of (38) or (39) (``obstab pmsm stability``).

    Same keywords as :func:`poles` (speeds p.u.); returns a :class:`StabilityReport`.
    """
    return StabilityReport(_p._stability(config, loop, model, speed_min, speed_max, points, current, torque_sign))


def map(config, *, loop="flux", model="closed-loop", speed_min=None, speed_max=None, speed_points=101,
        current_min=0.0, current_max=1.5, current_points=16, torque_sign=1):  # noqa: A001 (the CLI verb)
    """Spectral abscissa of (38) or (39) over speed x current (``obstab pmsm map``).

    Speeds p.u. (defaults as :func:`poles`), currents p.u. of I_B (>= 0). Returns a
    :class:`StabilityMap`; analysis.threads sets the worker threads (the GIL is released).
    """
    return StabilityMap(_p._map(config, loop, model, speed_min, speed_max, speed_points, current_min,
                                current_max, current_points, torque_sign))


def matrix(config, *, speed, loop="flux", model="closed-loop", current=1.0, torque_sign=1):
    """The state matrix of (38) or (39) at one speed (p.u.) (``obstab pmsm matrix``).

    Returns a dict: ``A`` (n, n) array (1/s), ``states`` (names), ``speed_pu``, ``current_pu``.
    """
    return _p.matrix(config, speed=speed, loop=loop, model=model, current=current, torque_sign=torque_sign)


class Loop:
    """An adaptation loop broken at its adaptation input at one speed (``obstab pmsm bode|margins``).

    loop: ``"speed"`` (the speed adaptation (8) of the observer without parameter adaptation),
    ``"flux"`` (the PM-flux adaptation (18) in (38)) or ``"resistance"`` (the R_s adaptation (19)
    in (39)); speed in p.u., current in p.u. of I_B. L(s) = C (sI - A)^-1 B for unit negative
    feedback; closing it gives the closed loop of :func:`poles`.
    """

    def __init__(self, config, *, loop="speed", speed, current=1.0, torque_sign=1):
        self._impl = _p.Loop(config, loop=loop, speed=speed, current=current, torque_sign=torque_sign)
        self.loop, self.speed_pu, self.current_pu = loop, self._impl.speed_pu, self._impl.current_pu
        self.state_space = self._impl.state_space

    def frequency_response(self, w):
        """L(j w) at the frequencies w (rad/s), a complex array."""
        return self._impl.frequency_response(np.asarray(w, dtype=float))["value"]

    def bode(self, w):
        """The program's bode columns at w (rad/s): dict of w_rad_s, re, im, mag_db, phase_deg (unwrapped)."""
        d = self._impl.frequency_response(np.asarray(w, dtype=float))
        return {"w_rad_s": d["w_rad_s"], "re": d["value"].real, "im": d["value"].imag, "mag_db": d["mag_db"],
                "phase_deg": d["phase_deg"]}

    def margins(self, w_min=0.1, w_max=1e5, points=2000):
        """Gain margin (dB) and phase margin (deg) over [w_min, w_max] (rad/s, ``points`` log-spaced
        grid points), the smallest over all crossovers, with every crossover, the closed-loop poles
        (1/s) and the verdict. A margin is inf when there is no crossover, its frequency NaN."""
        return self._impl.margins(w_min, w_max, points)

    def poles(self):
        """The closed-loop poles eig(A - B C) (1/s, complex array sorted by (re, im))."""
        return self._impl.poles()

    def open_loop_poles(self):
        """The eigenvalues of A (1/s), sorted by (re, im)."""
        return self._impl.open_loop_poles()

    def to_scipy(self):
        """``scipy.signal.StateSpace`` of L."""
        return to_scipy(self.state_space)

    def to_control(self):
        """python-control's ``ss`` of L (ImportError when python-control is not importable)."""
        return to_control(self.state_space)

    def __repr__(self):
        return f"<obstab.pmsm.Loop {self.loop} at {self.speed_pu} p.u., {self.current_pu} p.u. current>"
