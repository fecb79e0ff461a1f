"""State spaces and grids shared by the model modules (obstab.core).

``StateSpace`` (A, B, C, D as numpy arrays, names, ``frequency_response(w)``), ``linspace`` and
``logspace`` (the grids of the obstab program), and the export of a state space or rational to
scipy.signal and python-control.
"""

from ._obstab.core import StateSpace, linspace, logspace

__all__ = ["StateSpace", "linspace", "logspace", "to_scipy", "to_control"]


def to_scipy(system):
    """``scipy.signal.StateSpace`` of a ``StateSpace`` (or ``scipy.signal.TransferFunction`` of a
    ``(num, den)`` pair, coefficients in descending powers of s)."""
    import scipy.signal

    if isinstance(system, tuple):
        return scipy.signal.TransferFunction(*system)
    return scipy.signal.StateSpace(system.A, system.B, system.C, system.D)


def to_control(system):
    """python-control's ``ss`` of a ``StateSpace`` (``tf`` of a ``(num, den)`` pair).

    Raises ImportError when python-control (the module ``control``) is not importable.
    """
    try:
        import control
    except ImportError as e:
        raise ImportError("to_control() needs python-control (the module 'control'), which is not "
                          "importable here; install it (pip install control) or use to_scipy()") from e
    if isinstance(system, tuple):
        return control.tf(*system)
    return control.ss(system.A, system.B, system.C, system.D)
