"""obstab: small-signal stability analysis of sensorless motor-drive observers.

The Python interface of the obstab library and program: a configuration object with the program's
keys, rules and messages (:class:`Config`), and the program's commands as functions returning
numpy arrays, in the submodules

* :mod:`obstab.pmsm` -- PMSM adaptive observer (paper 001): ``poles``, ``stability``, ``map``,
  ``matrix``, ``Loop`` (bode, margins);
* :mod:`obstab.im` -- induction-motor speed-adaptive observer (paper 002): ``poles``, ``map``,
  ``critical``, ``SpeedLoop`` (G'22 and the speed loop);
* :mod:`obstab.sim` -- ``simulate_pmsm``, ``simulate_im``: column dicts of numpy arrays;
* :mod:`obstab.tune` -- ``pmsm``: NLopt tuning of the PMSM loop gains;
* :mod:`obstab.testing` -- stability requirements raising ``AssertionError``;
* :mod:`obstab.core` -- ``StateSpace``, grids, scipy / python-control export.

Units: SI, speeds in p.u. of the rated electrical speed (PMSM) or mechanical r/min (IM), slips
and frequencies in electrical rad/s, eigenvalues in 1/s.
"""

from ._errors import ComputationError, InputError
from ._obstab import Config, __version__
from . import core, im, pmsm, sim, testing, tune

__all__ = ["Config", "InputError", "ComputationError", "core", "pmsm", "im", "sim", "tune", "testing",
           "__version__"]


def _config_from_dict(values):
    """A configuration from a dict: the defaults with each key set, in order.

    Keys are dotted (``{"pmsm.R_s": 1.2}``) or nested tables (``{"pmsm": {"R_s": 1.2}}``).
    """
    config = Config.defaults()

    def walk(prefix, table):
        for key, value in table.items():
            name = f"{prefix}.{key}" if prefix else str(key)
            if isinstance(value, dict):
                walk(name, value)
            else:
                config.set(name, value)

    walk("", values)
    config.validate()
    return config


Config.from_dict = staticmethod(_config_from_dict)
