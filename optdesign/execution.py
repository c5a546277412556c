"""Executors: run independent units of work (starts, evaluations, sweep points) with progress.

Every driver hands its units to ``executor.map(fn, items)`` and gets back ``(index, value)``
pairs in completion order; drivers sort by index so the answer never depends on the executor.
"""
from __future__ import annotations

import sys
from typing import Any, Callable, Iterable, Iterator

from .errors import InputError

EXECUTORS = ("serial",)


def progress_bar(total: int, desc: str, enabled: bool | None = None):
    """A tqdm bar on stderr (shown when ``enabled`` or, if None, when stderr is a terminal)."""
    from tqdm.auto import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, desc=desc, disable=not enabled, leave=False, file=sys.stderr)


class SerialExecutor:
    """Runs units one after the other in this process."""

    name = "serial"
    workers = 1

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any], progress=None) -> Iterator[tuple[int, Any]]:
        for i, item in enumerate(items):
            value = fn(item)
            if progress is not None:
                progress.update(1)
            yield i, value

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def get_executor(executor=None, workers: int | None = None, scheduler: str | None = None):
    """An executor from a name (``"serial"``), an executor object, or None (serial)."""
    if executor is None or executor == "serial":
        return SerialExecutor()
    if hasattr(executor, "map") and not isinstance(executor, str):
        return executor
    raise InputError(f"unknown executor {executor!r}; choose one of {', '.join(EXECUTORS)}")
