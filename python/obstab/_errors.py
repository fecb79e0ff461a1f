"""The exceptions of obstab: bad input (the obstab program's exit 2) and failed computations (exit 1)."""

import re

__all__ = ["InputError", "ComputationError"]

# "[source: ]key = value: rule" -- the one-line message of obstab's error policy
_ONE_LINE = re.compile(r"^(?:(?P<source>[^=]*?): )?(?P<key>[^\s=:][^\s=]*) = (?P<value>.*?): (?P<rule>.*)$")


class InputError(ValueError):
    """Bad input: a configuration key, a keyword argument or a file, in one line.

    ``str(e)`` is the obstab program's message without ``error: ``, e.g.
    ``set: pmsm.L_d = -1: must be > 0 (H)``. The attributes ``key``, ``value`` (as given) and
    ``rule`` hold its parts, ``source`` where the value came from (``set``, ``cfg.toml:3``; ``None``
    for a keyword argument); ``None`` where the message has another form.
    """

    def __init__(self, message, key=None, value=None, rule=None):
        super().__init__(message)
        self.source = None
        if key is None:
            m = _ONE_LINE.match(message)
            if m:
                self.source, key, value, rule = m.group("source"), m.group("key"), m.group("value"), m.group("rule")
        self.key, self.value, self.rule = key, value, rule


class ComputationError(RuntimeError):
    """A computation failed (no equilibrium, a diverged simulation): the program's exit 1."""
