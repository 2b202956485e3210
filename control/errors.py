"""The project's base exception. Every package raises subclasses of it."""


class LunarsweepError(Exception):
    """Base of every error lunarsweep raises on purpose (bad input, impossible plan, ...)."""


class InputError(LunarsweepError):
    """Bad user input: a file or a key that is not what the format allows.

    The CLI prints ``str(error)`` (one line per problem) and exits with 2.
    """
