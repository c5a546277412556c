"""Exceptions raised by optdesign."""


class InputError(ValueError):
    """Bad user input: the message names the bad value, what was expected and the fix."""


class SimulatorError(RuntimeError):
    """A simulator evaluation failed (exception, timeout, non-finite output)."""


class NonSmoothWarning(UserWarning):
    """A problem's objective or constraint has a kink the solvers cannot be given a smooth form of
    (``if_else``, or ``fmax`` inside other terms). Issued once when the problem is compiled;
    filter it with ``warnings.filterwarnings("ignore", category=od.NonSmoothWarning)``."""
