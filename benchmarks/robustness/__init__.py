"""Public robustness suite: Hock-Schittkowski problems and classic design problems.

``CASES`` maps a name to a :class:`~benchmarks.robustness.cases.Case`; ``SUBSET`` names the
ten problems the test suite runs. ``python -m benchmarks.robustness.run`` measures every
method on every case (see :mod:`benchmarks.robustness.run`).
"""
from .cases import CASES, Case, Evaluator, transcription_check  # noqa: F401
from . import hs, classics  # noqa: F401,I001  (register the cases, Hock-Schittkowski first)
