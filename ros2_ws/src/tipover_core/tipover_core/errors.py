"""Exceptions raised by tipover_core.

Every error derives from :class:`TipoverError`, so callers (the ROS nodes) can catch one type,
log it and keep running. A predicted tip-over is a *result*, never an exception.
"""

from __future__ import annotations


class TipoverError(Exception):
    """Root of all tipover_core errors."""


class ModelError(TipoverError, ValueError):
    """Machine parameters are missing, of the wrong type or physically impossible."""


class StateError(TipoverError, ValueError):
    """A state or input vector has the wrong shape, is non-finite or out of range."""

    def __init__(self, what: str, expected: str, actual: object) -> None:
        """Compose the message from what was checked, what was expected and what was found."""
        super().__init__(f"{what}: expected {expected}, got {actual!r}")
        self.what = what
        self.expected = expected
        self.actual = actual

    def __reduce__(self) -> tuple[type[StateError], tuple[str, str, object]]:
        """Pickle by the constructor's arguments (exceptions cross process pools)."""
        return (type(self), (self.what, self.expected, self.actual))


class RolloutError(TipoverError, RuntimeError):
    """Numerical integration failed (raised only when the caller asked for ``strict``)."""
