"""Errors of the whole-body controller package."""

from control.errors import LunarsweepError


class WbcError(LunarsweepError):
    """A whole-body controller setting or input is not usable (unknown solver, bad task, ...)."""
