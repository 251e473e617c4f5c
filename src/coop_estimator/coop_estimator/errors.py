"""The project's own exceptions.

Every package of coop raises these (never ``assert``) so that a caller can catch one family:

* :class:`CoopError` is the base of everything coop raises on purpose.
* :class:`ConfigurationError` is a bad argument, parameter or scenario field. Its message names
  the field, the value received and what was expected, e.g.
  ``k0 = -1.0: expected a finite number > 0``.
* :class:`ShapeError` is an array of the wrong shape (a :class:`ConfigurationError`).
* :class:`GraphError` is a communication graph that is not usable (not strongly connected,
  self-loops, duplicate edges, ids out of range).
* :class:`NumericalError` is an estimator or solver that cannot do its job at run time (a singular
  matrix, a non-finite intermediate result). Solvers raise it; they never return ``None``.
"""

from __future__ import annotations


class CoopError(Exception):
    """Base class of every exception coop raises on purpose."""


class ConfigurationError(CoopError, ValueError):
    """A bad argument, parameter or configuration field.

    Args:
        field: name of the argument / parameter / YAML field (dotted path for nested fields).
        value: the value received (it is shown with ``repr``, shortened if long).
        expected: what would have been accepted, in words.
    """

    def __init__(self, field: str, value: object, expected: str) -> None:
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{field} = {_short_repr(value)}: expected {expected}")


class ShapeError(ConfigurationError):
    """An array argument of the wrong shape."""


class GraphError(ConfigurationError):
    """A communication graph that cannot be used (seed 001, section II)."""


class NumericalError(CoopError, ArithmeticError):
    """A computation that cannot produce a valid result (singular matrix, non-finite value)."""


def _short_repr(value: object, limit: int = 120) -> str:
    text = repr(value)
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return text
