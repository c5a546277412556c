"""optdesign: design optimisation on CasADi with exact derivatives.

Declare a :class:`Problem`, then hand it to a driver: :func:`solve`, :func:`multistart`, ...
"""
from .errors import InputError, SimulatorError
from .problem import Problem, bounded
from .compiled import CompiledProblem, compile
from .history import History
from .result import Result, MultistartResult, Optimum
from .drivers.local import solve
from .drivers.multistart import multistart

__version__ = "0.1.0"

__all__ = [
    "InputError", "SimulatorError", "Problem", "bounded", "CompiledProblem", "compile", "History",
    "Result", "MultistartResult", "Optimum", "solve", "multistart", "__version__",
]
