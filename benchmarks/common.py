"""What the benchmarks share: timing side by side on a shared machine, and cold runs in a fresh interpreter.

* :func:`alternate` times several sides in turn, ``repeats`` times, and returns each side's
  median (a busy spell of the machine hits every side, and the median drops it);
* :func:`fresh` runs a module-level function of a benchmark in a new Python process and returns
  what it returns (JSON): the *cold* figure of a side, with nothing built, compiled, loaded or
  started before it. The function times itself after its imports (the interpreter start and
  the imports are the same for any Python program and are reported apart).
"""
from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def alternate(sides: dict, repeats: int) -> dict:
    """``{name: (median seconds, [seconds...], last value)}`` of calling each ``sides[name]()`` in turn."""
    times = {name: [] for name in sides}
    values = {}
    for _ in range(repeats):
        for name, fn in sides.items():
            t0 = time.perf_counter()
            values[name] = fn()
            times[name].append(time.perf_counter() - t0)
    return {name: (statistics.median(t), t, values[name]) for name, t in times.items()}


def fresh(module: str, function: str, *args, timeout: float = 600.0) -> dict:
    """``module.function(*args)`` in a new interpreter (the JSON it returns); adds ``process_s``,
    the wall time of the whole child process."""
    code = (f"import json, sys; sys.path.insert(0, {str(ROOT)!r}); import {module} as m; "
            f"print('@@' + json.dumps(m.{function}(*{list(args)!r})))")
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        raise RuntimeError(f"{module}.{function} failed in a fresh process: {done.stderr[-1500:]}")
    line = next(s for s in reversed(done.stdout.splitlines()) if s.startswith("@@"))
    out = json.loads(line[2:])
    out["process_s"] = time.perf_counter() - t0
    return out


def spread(values) -> list[float]:
    """[min, max] of a list of figures."""
    return [min(values), max(values)]


def replace_readme_block(readme, start: str, end: str, content: str, heading: str) -> None:
    """Put ``content`` between the README's ``start`` and ``end`` markers (a new section ``heading``
    at the end of the file when the markers are missing)."""
    readme = Path(readme)
    text = readme.read_text()
    block = f"{start}\n{content}\n{end}"
    if start in text and end in text:
        text = text[: text.index(start)] + block + text[text.index(end) + len(end):]
    else:
        text = text.rstrip() + f"\n\n## {heading}\n\n" + block + "\n"
    readme.write_text(text)
