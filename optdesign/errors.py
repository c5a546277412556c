"""Exceptions raised by optdesign."""


class InputError(ValueError):
    """Bad user input: the message names the bad value, what was expected and the fix."""


class SimulatorError(RuntimeError):
    """A simulator evaluation failed (exception, timeout, non-finite output)."""
