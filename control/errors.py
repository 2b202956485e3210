"""The project's base exception. Every package raises subclasses of it."""


class LunarsweepError(Exception):
    """Base of every error lunarsweep raises on purpose (bad input, impossible plan, ...)."""


class InputError(LunarsweepError):
    """Bad user input: a file or a key that is not what the format allows.

    The CLI prints ``str(error)`` (one line per problem) and exits with 2.
    """


class ControlError(LunarsweepError, ValueError):
    """A control-law argument or setting that cannot work (non-positive stiffness, unstable rate, ...).

    Also a :class:`ValueError`, so callers that validate numbers generically catch it.
    """
