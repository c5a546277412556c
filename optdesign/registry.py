"""Find problems by name (modules in ``problems/``) or load them from a user's Python file."""
from __future__ import annotations

import importlib
import importlib.util
import inspect
import pkgutil
import sys
from pathlib import Path
from typing import Callable

from .errors import InputError
from .problem import Problem


def _module_builders(module) -> dict[str, Callable]:
    table = getattr(module, "PROBLEMS", None)
    if isinstance(table, dict):
        return dict(table)
    if callable(getattr(module, "build", None)):
        return {module.__name__.rsplit(".", 1)[-1].replace("_", "-"): module.build}
    return {}


def available() -> dict[str, tuple[str, Callable]]:
    """Registered problems: name -> (module name, builder)."""
    import problems

    out = {}
    for info in sorted(pkgutil.iter_modules(problems.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"problems.{info.name}")
        for name, builder in _module_builders(module).items():
            out[name] = (module.__name__, builder)
    return out


def _load_file(path: Path):
    if not path.is_file():
        raise InputError(f"problem file {str(path)!r} does not exist")
    mod_name = f"optdesign_user_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        raise InputError(f"cannot read {str(path)!r} as a Python module")
    module = importlib.util.module_from_spec(spec)
    try:
        sys.modules[mod_name] = module
        spec.loader.exec_module(module)
    except InputError:
        raise
    except SyntaxError as exc:
        raise InputError(f"problem file {str(path)!r} has a syntax error at line {exc.lineno}: {exc.msg}") from None
    except Exception as exc:  # a user's file may raise anything
        raise InputError(f"problem file {str(path)!r} failed to load: {type(exc).__name__}: {exc}") from None
    return module


def builder_for(spec: str) -> tuple[Callable, dict]:
    """The builder for a registered name or a ``.py`` path, and its source record."""
    if spec.endswith(".py") or "/" in spec or Path(spec).suffix == ".py":
        path = Path(spec)
        module = _load_file(path)
        builders = _module_builders(module)
        if not builders:
            raise InputError(f"problem file {spec!r} must define build(**params) -> od.Problem")
        if len(builders) > 1 and "build" not in vars(module):
            raise InputError(f"problem file {spec!r} defines several problems ({', '.join(builders)}); "
                             "add a build() function")
        builder = module.build if callable(getattr(module, "build", None)) else next(iter(builders.values()))
        return builder, {"path": str(path.resolve())}
    table = available()
    if spec not in table:
        raise InputError(f"unknown problem {spec!r}; known problems: {', '.join(table)} "
                         "(or give a path to a .py file exposing build(**params))")
    return table[spec][1], {"name": spec, "module": table[spec][0]}


def build_kwargs(builder: Callable) -> set[str]:
    """Keyword arguments a builder accepts (empty for ``**kwargs``-only builders)."""
    try:
        sig = inspect.signature(builder)
    except (TypeError, ValueError):
        return set()
    return {n for n, p in sig.parameters.items() if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}


def load(spec: str, **kwargs) -> Problem:
    """Build a problem from a registered name or a file path with builder keyword arguments.

    The returned problem records its source in ``problem.metadata["source"]`` so that worker
    processes can rebuild it.
    """
    builder, source = builder_for(spec)
    accepted = build_kwargs(builder)
    unknown = sorted(set(kwargs) - accepted)
    if unknown:
        raise InputError(f"problem {spec!r} does not take build argument(s) {', '.join(unknown)}; "
                         f"it takes: {', '.join(sorted(accepted)) or 'none'}")
    try:
        problem = builder(**kwargs)
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"building problem {spec!r} failed: {type(exc).__name__}: {exc}") from None
    if not isinstance(problem, Problem):
        raise InputError(f"build() of {spec!r} returned {type(problem).__name__}, expected od.Problem")
    problem.metadata["source"] = dict(source, kwargs=dict(kwargs))
    return problem


def rebuild(source: dict) -> Problem:
    """Rebuild a problem from ``problem.metadata["source"]`` (used by worker processes)."""
    spec = source.get("path") or source.get("name")
    if not spec:
        raise InputError("problem has no recorded source; load it with od.registry.load(...)")
    return load(spec, **source.get("kwargs", {}))
