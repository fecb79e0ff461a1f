"""Induction-motor speed-adaptive full-order observer (paper 002): the ``obstab im`` commands.

Every function takes an :class:`obstab.Config` first and the program's options as keywords
(``--speed-rpm-min`` -> ``speed_rpm_min``). Speeds in mechanical r/min (default -1 .. 1 p.u.,
i.e. -/+ 60 f_N / p r/min), slips and frequencies in electrical rad/s, eigenvalues in 1/s. The
observer gains follow im.observer.method of the configuration.
"""

import numpy as np

from . import _obstab
from .core import to_control, to_scipy

_i = _obstab.im

__all__ = ["poles", "map", "critical", "SpeedLoop", "ObserverPoleLoci", "StabilityMap"]


def _observer(config, method=None, k=None, zeta=None, wn_min=None):
    """The configuration with the program's observer options (--method, --k, --zeta, --wn-min) applied:
    im.observer.method ("conventional", "proposed" or "poles"), im.observer.k (conventional (12)),
    im.observer.zeta and im.observer.wn_min (rad/s; proposed (21)). The configuration itself is left
    unchanged; the values are checked by the keys' rules."""
    given = {"method": method, "k": k, "zeta": zeta, "wn_min": wn_min}
    if all(v is None for v in given.values()):
        return config
    c = config.copy()
    for name, value in given.items():
        if value is not None:
            c.set("im.observer." + name, float(value) if name != "method" else value)
    return c


class ObserverPoleLoci:
    """Observer pole loci (6) beside the motor poles (3) against speed (Figs. 3, 6).

    ``speed_rpm`` (N,), ``speed_pu`` (N,), ``observer`` and ``motor`` (N, 4) complex (1/s; column k
    is branch k), ``branch`` (4,) int.
    """

    def __init__(self, d):
        self.speed_rpm, self.speed_pu = d["speed_rpm"], d["speed_pu"]
        self.observer, self.motor = d["observer"], d["motor"]
        self.branch = np.arange(self.observer.shape[1], dtype=np.int64)

    def __repr__(self):
        return f"<ObserverPoleLoci: {len(self.speed_rpm)} speeds>"


class StabilityMap:
    """Stability of the 5-state closed loop (6)+(8) over speed (rows, r/min) x slip (columns, rad/s).

    ``max_real_part`` (N, M) (1/s), ``stable`` (N, M) int (1 stable, 0 not stable, -1 undetermined),
    ``critical_condition`` (N, M) int (condition (13) holds), ``omega_e`` (N, M) (rad/s),
    ``critical_condition_agreement`` (fraction of points where (13) agrees with the verdict).
    """

    def __init__(self, d, omega_e):
        self.speed_rpm, self.slip = d["speed_rpm"], d["slip"]
        self.max_real_part = d["max_real_part"]
        shape = self.max_real_part.shape
        self.stable = d["stable"].reshape(shape)
        self.critical_condition = d["critical_condition"].reshape(shape)
        self.critical_condition_agreement = d["critical_condition_agreement"]
        self.omega_e = omega_e

    def __repr__(self):
        n, m = self.max_real_part.shape
        return f"<StabilityMap: {n} speeds x {m} slips, {int((self.stable != 1).sum())} not stable>"


def poles(config, *, speed_rpm_min=None, speed_rpm_max=None, points=73, method=None, k=None, zeta=None,
          wn_min=None):
    """Observer and motor pole loci against speed (``obstab im poles``); an :class:`ObserverPoleLoci`.

    method, k, zeta, wn_min: the observer gain design (default: im.observer.* of the configuration).
    """
    config = _observer(config, method, k, zeta, wn_min)
    return ObserverPoleLoci(_i._poles(config, speed_rpm_min, speed_rpm_max, points))


def map(config, *, speed_rpm_min=None, speed_rpm_max=None, speed_points=73, slip_min=None, slip_max=None,
        slip_points=61, method=None, k=None, zeta=None, wn_min=None):  # noqa: A001 (the CLI verb)
    """Stability of the closed loop over speed x slip (``obstab im map``), with condition (13).

    Slip defaults: -/+ 30 rad/s x im.f_N / 60 Hz; method, k, zeta, wn_min as :func:`poles`.
    Returns a :class:`StabilityMap`.
    """
    config = _observer(config, method, k, zeta, wn_min)
    d = _i._map(config, speed_rpm_min, speed_rpm_max, speed_points, slip_min, slip_max, slip_points)
    pole_pairs = config.get("im.poles") / 2
    omega_r = d["speed_rpm"] * (2 * np.pi / 60 * pole_pairs)
    return StabilityMap(d, omega_r[:, None] + d["slip"][None, :])


def critical(config, *, speed_rpm_min=None, speed_rpm_max=None, points=73, method=None, k=None, zeta=None,
             wn_min=None):
    """Critical frequency w_c (14) over speed (``obstab im critical``): dict of speed_rpm, omega_r,
    omega_c (electrical rad/s) arrays. method, k, zeta, wn_min as :func:`poles`."""
    config = _observer(config, method, k, zeta, wn_min)
    return _i._critical(config, speed_rpm_min, speed_rpm_max, points)


class SpeedLoop:
    """G'22(s) of (9) and the speed loop L(s) = |lambda_r|^2 G'22(s) (K_P + K_I/s) of (10) at one
    operating point (``obstab im bode`` without / with ``--loop``).

    speed_rpm: rotor speed (mechanical r/min; default im.rated_rpm), slip: w_e - w_r (rad/s).
    """

    def __init__(self, config, *, speed_rpm=None, slip=0.0, method=None, k=None, zeta=None, wn_min=None):
        config = _observer(config, method, k, zeta, wn_min)
        self._impl = _i.SpeedLoop(config, speed_rpm=speed_rpm, slip=slip)
        self.speed_rpm, self.slip = self._impl.speed_rpm, slip
        self.omega_r, self.omega_e = self._impl.omega_r, self._impl.omega_e

    def g22_response(self, w):
        """G'22(j w) at w (rad/s), a complex array (Figs. 4, 7)."""
        return self._impl.g22_response(np.asarray(w, dtype=float))["value"]

    def bode(self, w, loop=False):
        """The program's bode columns at w (rad/s): w_rad_s, re, im, mag_db, phase_deg of G'22 (or of L
        with loop=True)."""
        w = np.asarray(w, dtype=float)
        d = self._impl._analysis(w) if loop else self._impl.g22_response(w)
        return {"w_rad_s": d["w_rad_s"], "re": d["value"].real, "im": d["value"].imag, "mag_db": d["mag_db"],
                "phase_deg": d["phase_deg"]}

    def frequency_response(self, w):
        """L(j w) of the speed loop at w (rad/s), a complex array."""
        return self._impl._analysis(np.asarray(w, dtype=float))["value"]

    def margins(self, w_min=0.1, w_max=1e4, points=400):
        """Gain (dB) and phase (deg) margins of L over [w_min, w_max] (rad/s; searched on
        max(2000, points) frequencies), the closed-loop poles (1/s) and the verdict."""
        d = self._impl._analysis(_obstab.core.logspace(w_min, w_max, points))
        return {k: d[k] for k in ("gain_margin_db", "phase_crossover_w", "phase_margin_deg", "gain_crossover_w",
                                  "closed_loop_poles", "closed_loop_stable")}

    def poles(self):
        """The 5 closed-loop poles of (10) (1/s), sorted by (re, im)."""
        return self._impl._analysis(np.array([1.0]))["closed_loop_poles"]

    def zeros(self):
        """The zeros of G'22 (1/s), sorted by (re, im)."""
        return self._impl.g22_zeros()

    def critical_frequency(self):
        """w_c of (14) (electrical rad/s); condition (13): w_e (w_e - w_c) > 0."""
        return self._impl.critical_frequency()

    def g22(self):
        """(num, den) of G'22, descending powers of s."""
        return self._impl.g22_rational()

    def loop(self):
        """(num, den) of L(s), descending powers of s."""
        return self._impl.loop_rational()

    def to_scipy(self, which="loop"):
        """``scipy.signal.TransferFunction`` of L (which="loop") or of G'22 (which="g22")."""
        return to_scipy(self.g22() if which == "g22" else self.loop())

    def to_control(self, which="loop"):
        """python-control's ``tf`` of L or G'22 (ImportError when python-control is not importable)."""
        return to_control(self.g22() if which == "g22" else self.loop())

    def __repr__(self):
        return f"<obstab.im.SpeedLoop at {self.speed_rpm} r/min, slip {self.slip} rad/s>"
