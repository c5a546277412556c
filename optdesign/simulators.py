"""Simulators: the expensive black boxes that surrogate-based drivers sample.

A simulator is anything callable as ``simulate(x: dict) -> dict``: it takes the design point
(variable name -> value, user units) and returns the responses (name -> float). Two kinds ship:

* a plain Python callable (wrapped by :func:`as_simulator`);
* :class:`Command`, an adapter for an external program (ABAQUS, LS-DYNA, a shell script): it
  fills an argv template with the point, runs it with a timeout and retries, and parses its output.

A Problem can name the simulator behind its responses: ``p.metadata["simulator"] = simulate``
(a problem file or plugin does this in ``build()``). :func:`for_problem` returns it, or, when the
problem names none, a :class:`ProblemSimulator` that evaluates the problem's own expressions (a
test function, or a cheap model standing in for the expensive one). The surrogate drivers use it
when they are given a Problem and no simulator, and so does ``optdesign ego PROBLEM``.

:func:`evaluate_points` runs a simulator over many points through an executor
(:mod:`optdesign.execution`) and returns one :class:`Evaluation` per point. A failed, timed-out or
non-finite evaluation is never dropped: it is kept with ``ok=False`` and its message, and the caller
decides (the surrogate driver excludes it from the fit with a warning). With ``store=`` every
evaluation is committed to a study (:mod:`optdesign.study`, unit kind ``"evaluation"``: inputs,
responses, status ``ok``/``error``/``timeout``/``nan``, error message, duration) as it completes, and
``resume=True`` reads recorded evaluations back instead of running the simulator again.
"""
from __future__ import annotations

import json
import math
import os
import re
import shlex
import subprocess
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

from .errors import InputError, SimulatorError
from .run import Run

__all__ = ["Evaluation", "Command", "ProblemSimulator", "as_simulator", "for_problem", "evaluate_points",
           "parse_json", "parse_key_value", "SimulatorError"]


@dataclass
class Evaluation:
    """One simulator run: the point, its responses, and whether it can be used."""

    index: int
    x: dict
    responses: dict = field(default_factory=dict)
    ok: bool = True
    message: str = ""
    wall_time: float = 0.0
    attempts: int = 1
    round: int = 0
    status: str = ""     # "ok", "error", "timeout" or "nan" (set from ok/message when left empty)
    resumed: bool = False  # read back from a study store, not run

    def __post_init__(self):
        if not self.status:
            self.status = "ok" if self.ok else ("timeout" if "timed out" in self.message else "error")

    def to_dict(self) -> dict:
        return {"index": self.index, "round": self.round, "x": dict(self.x), "responses": dict(self.responses),
                "ok": self.ok, "status": self.status, "message": self.message, "wall_time": self.wall_time,
                "attempts": self.attempts}


# -- output parsers ------------------------------------------------------------------------
def parse_json(text: str) -> dict:
    """Parse responses from JSON output; the last line that is a JSON object wins."""
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                data = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(data, dict):
                return data
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        raise SimulatorError(f"could not find a JSON object in the program output: {text.strip()[-200:]!r}") from None
    if not isinstance(data, dict):
        raise SimulatorError(f"program output is JSON but not an object: {text.strip()[-200:]!r}")
    return data


_KV = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_.\-]*)\s*[=:]\s*([^\s,;]+)\s*$")


def parse_key_value(text: str) -> dict:
    """Parse ``name = value`` (or ``name: value``) lines; other lines are ignored."""
    out = {}
    for line in text.splitlines():
        m = _KV.match(line)
        if m:
            try:
                out[m.group(1)] = float(m.group(2))
            except ValueError:
                continue
    if not out:
        raise SimulatorError(f"no 'name = value' lines in the program output: {text.strip()[-200:]!r}")
    return out


_PARSERS = {"json": parse_json, "key=value": parse_key_value, "kv": parse_key_value}


class Command:
    """Run an external program as a simulator.

    Parameters
    ----------
    argv : sequence of str or str
        Command template. Each element is formatted with the point (``{x1}``, ``{x1:.6g}``), plus
        ``{input}`` (a JSON file holding the point), ``{output}`` (a file path the program may
        write its responses to) and ``{workdir}`` (a fresh directory per run). A string is split
        with :func:`shlex.split`.
    parser : {"json", "key=value"} or callable
        How to read the responses: from the ``{output}`` file when the program wrote it, else from
        its standard output. A callable gets the text and returns a dict.
    timeout : float, optional
        Seconds before a run is killed and counted as failed.
    retries : int
        Extra attempts after a failure (non-zero exit, timeout, unparsable output).
    responses : sequence of str, optional
        Names that must be present in the parsed output; a missing one fails the run.
    env, cwd : optional
        Environment overrides and working directory for the program.
    keep_workdir : bool
        Keep each run's directory (for debugging); removed otherwise.

    Examples
    --------
    >>> sim = Command(["python3", "drop.py", "--r1", "{x1}", "--out", "{output}"], parser="json", timeout=600)
    >>> sim({"x1": 0.04})  # doctest: +SKIP
    """

    def __init__(self, argv, parser="json", timeout: float | None = None, retries: int = 0,
                 responses: Sequence[str] | None = None, env: dict | None = None, cwd=None,
                 keep_workdir: bool = False, name: str | None = None):
        if isinstance(argv, str):
            argv = shlex.split(argv)
        argv = list(argv)
        if not argv or not all(isinstance(a, str) for a in argv):
            raise InputError(f"Command argv must be a non-empty list of strings, got {argv!r}")
        if isinstance(parser, str):
            if parser not in _PARSERS:
                raise InputError(f"unknown parser {parser!r}; choose 'json', 'key=value' or pass a callable")
            parser = _PARSERS[parser]
        elif not callable(parser):
            raise InputError(f"parser must be 'json', 'key=value' or a callable, got {parser!r}")
        if timeout is not None and not (isinstance(timeout, (int, float)) and timeout > 0):
            raise InputError(f"timeout must be a positive number of seconds or None, got {timeout!r}")
        if not isinstance(retries, int) or retries < 0:
            raise InputError(f"retries must be a non-negative integer, got {retries!r}")
        self.argv, self.parser, self.timeout, self.retries = argv, parser, timeout, retries
        self.responses = list(responses) if responses else None
        self.env, self.cwd, self.keep_workdir = env, cwd, keep_workdir
        self.name = name or Path(argv[0]).name
        self.last_attempts = 0

    def __repr__(self) -> str:
        return f"Command({' '.join(self.argv)!r}, timeout={self.timeout}, retries={self.retries})"

    def _format(self, x: dict, files: dict) -> list[str]:
        values = dict(files)
        values.update(x)
        try:
            return [a.format(**values) for a in self.argv]
        except KeyError as exc:
            raise InputError(f"Command template uses {{{exc.args[0]}}} which is neither a variable "
                             f"({', '.join(x)}) nor one of input, output, workdir") from None

    def run_once(self, x: dict) -> dict:
        """One attempt; raises :class:`SimulatorError` on any failure."""
        workdir = Path(tempfile.mkdtemp(prefix="od-sim-"))
        try:
            inp, outp = workdir / "input.json", workdir / "output.txt"
            inp.write_text(json.dumps(x))
            argv = self._format(x, {"input": str(inp), "output": str(outp), "workdir": str(workdir)})
            env = None if self.env is None else {**os.environ, **{k: str(v) for k, v in self.env.items()}}
            try:
                proc = subprocess.run(argv, capture_output=True, text=True, timeout=self.timeout, env=env,
                                      cwd=self.cwd or workdir)
            except subprocess.TimeoutExpired:
                raise SimulatorError(f"{self.name} timed out after {self.timeout:g} s") from None
            except OSError as exc:
                raise SimulatorError(f"{self.name} could not be started: {exc}") from None
            if proc.returncode != 0:
                tail = (proc.stderr or proc.stdout).strip()[-300:]
                raise SimulatorError(f"{self.name} exited with status {proc.returncode}: {tail}")
            text = outp.read_text() if outp.exists() and outp.stat().st_size else proc.stdout
            try:
                data = self.parser(text)
            except SimulatorError:
                raise
            except Exception as exc:  # a user's parser may raise anything
                raise SimulatorError(f"parsing the output of {self.name} failed: {type(exc).__name__}: {exc}") from None
            if not isinstance(data, dict):
                raise SimulatorError(f"the parser returned {type(data).__name__}, expected a dict of responses")
            if self.responses:
                missing = [r for r in self.responses if r not in data]
                if missing:
                    raise SimulatorError(f"{self.name} output lacks response(s) {', '.join(missing)}")
            return data
        finally:
            if not self.keep_workdir:
                import shutil

                shutil.rmtree(workdir, ignore_errors=True)

    def __call__(self, x: dict) -> dict:
        last = None
        for attempt in range(self.retries + 1):
            self.last_attempts = attempt + 1
            try:
                return self.run_once(x)
            except SimulatorError as exc:
                last = exc
        raise SimulatorError(f"{last} (after {self.retries + 1} attempt(s))")


class ProblemSimulator:
    """A Problem's own expressions as a simulator: ``x -> {objective, constraint and output name: value}``.

    Parameters
    ----------
    problem : Problem or CompiledProblem
    params : dict, optional
        Parameter values (default the declared ones).
    """

    def __init__(self, problem, params: dict | None = None):
        from . import compiled

        self.cp = compiled.compile(problem)
        self.pvec = self.cp.param_vector(params)
        self.name = self.cp.name

    def __call__(self, x: dict) -> dict:
        ev = self.cp.evaluate(x, pvec=self.pvec)
        return {**ev["objectives"], **ev["constraints"], **ev["outputs"]}

    def __repr__(self) -> str:
        return f"ProblemSimulator({self.name!r})"


def for_problem(problem, params: dict | None = None) -> Callable[[dict], dict]:
    """The simulator a Problem names in ``metadata["simulator"]``, else its own expressions (:class:`ProblemSimulator`)."""
    declared = getattr(problem, "metadata", {}).get("simulator")
    if declared is not None:
        return as_simulator(declared)
    if not (hasattr(problem, "variables") and hasattr(problem, "objectives")):
        raise InputError(f"no simulator given: pass simulate(x: dict) -> dict, or a Problem (whose expressions, or "
                         f"metadata['simulator'], are evaluated); got a {type(problem).__name__} spec")
    return ProblemSimulator(problem, params)


def as_simulator(simulator) -> Callable[[dict], dict]:
    """Check that ``simulator`` is callable as ``simulate(x: dict) -> dict`` and return it."""
    if not callable(simulator):
        raise InputError(f"a simulator must be callable as simulate(x: dict) -> dict or an od.simulators.Command, "
                         f"got {type(simulator).__name__}")
    return simulator


class _EvaluationUnit:
    """Runs one point; never raises, so one failure cannot stop a batch (picklable)."""

    # a simulator is user code or an external program, not CasADi construction: the threads of a
    # Dask worker may run several at once (see optdesign.execution._run_chunk)
    thread_safe = True

    def __init__(self, simulator, responses, round: int = 0):
        self.simulator, self.responses, self.round = simulator, responses, round

    def __call__(self, item):
        ev = self._run(item)
        ev.round = self.round
        return ev

    def _run(self, item):
        index, x = item
        t0 = time.perf_counter()
        attempts = 1
        try:
            out = self.simulator(dict(x))
            attempts = getattr(self.simulator, "last_attempts", 1) or 1
            if not isinstance(out, dict):
                raise SimulatorError(f"simulator returned {type(out).__name__}, expected a dict of responses")
            values = {}
            for name in (self.responses or list(out)):
                if name not in out:
                    raise SimulatorError(f"simulator output lacks response {name!r} (has {', '.join(map(str, out))})")
                try:
                    values[name] = float(out[name])
                except (TypeError, ValueError):
                    raise SimulatorError(f"response {name!r} is not a number: {out[name]!r}") from None
            bad = [k for k, v in values.items() if not math.isfinite(v)]
            if bad:
                return Evaluation(index, dict(x), values, False, f"non-finite response(s): {', '.join(bad)}",
                                  time.perf_counter() - t0, attempts, status="nan")
            return Evaluation(index, dict(x), values, True, "", time.perf_counter() - t0, attempts)
        except Exception as exc:  # the simulator is user code: record whatever it raises
            msg = str(exc) if isinstance(exc, SimulatorError) else f"{type(exc).__name__}: {exc}"
            return Evaluation(index, dict(x), {}, False, msg, time.perf_counter() - t0,
                              getattr(self.simulator, "last_attempts", attempts) or attempts)


def evaluate_points(simulator, points: Sequence[dict], responses: Sequence[str] | None = None, executor=None,
                    workers: int | None = None, progress: bool | None = None, start_index: int = 0,
                    round: int = 0, warn: bool = True, store=None, resume: bool = False,
                    scheduler: str | None = None, name: str | None = None) -> list[Evaluation]:
    """Run ``simulator`` at every point through an executor; one :class:`Evaluation` per point.

    Failures (exceptions, timeouts, missing or non-finite responses) come back with ``ok=False``
    and a message; with ``warn`` a :class:`UserWarning` lists them.

    Parameters
    ----------
    simulator : callable or Command
    points : sequence of dict
        Design points (variable name -> value); point ``i`` is evaluation ``start_index + i``.
    responses : sequence of str, optional
        Responses every run must return (a missing one fails the run).
    executor, workers, scheduler
        Where the runs execute (see :mod:`optdesign.execution`).
    store : str, Path or optdesign.study.Study, optional
        Record every evaluation (kind ``"evaluation"``) as it completes. A path opens (and
        closes) a study of driver ``"evaluate"`` for simulator ``name``; an open Study is used
        as it is (the surrogate driver shares one across its rounds).
    resume : bool
        With a path: continue the study in it. Recorded evaluations (failed ones included)
        are read back instead of run; their inputs must equal this run's points.
    name : str, optional
        The simulator's name in the store (default its ``name`` attribute or function name).

    Raises
    ------
    StudyInterrupted
        On Ctrl-C, after the completed evaluations are stored.
    """
    simulator = as_simulator(simulator)
    responses = list(responses) if responses else None
    items = [(start_index + i, dict(p)) for i, p in enumerate(points)]
    label = name or getattr(simulator, "name", None) or getattr(simulator, "__name__", None) \
        or type(simulator).__name__
    with Run(str(label), "evaluate", options={"responses": responses}, store=store, resume=resume,
             executor=executor, workers=workers, scheduler=scheduler, kind="evaluation", total=len(items),
             progress=progress) as run:
        evals = run.map_units("evaluation", _EvaluationUnit(simulator, responses, round), items, first=start_index,
                              save=lambda i, ev: _evaluation_record(ev),
                              load=lambda i, record: evaluation_from_record(run.study, items[i], record, round),
                              desc="simulator")
        run.finish(evals, summary=lambda: {"evaluations": len(items), "failed": sum(not e.ok for e in evals),
                                           "resumed": sum(e.resumed for e in evals),
                                           "failed_evaluations": [e.to_dict() for e in evals if not e.ok]})
    failed = [e for e in evals if not e.ok]
    if failed and warn:
        lines = "; ".join(f"run {e.index}: {e.message}" for e in failed[:5])
        more = f" (+{len(failed) - 5} more)" if len(failed) > 5 else ""
        warnings.warn(f"{len(failed)} of {len(evals)} simulator evaluation(s) failed and are excluded from the "
                      f"fit: {lines}{more}", UserWarning, stacklevel=2)
    return evals


def _evaluation_record(ev: Evaluation) -> dict:
    """The stored unit of one evaluation (``Study.record`` keywords, kind ``"evaluation"``)."""
    return {"payload": {"responses": ev.responses, "attempts": ev.attempts, "round": ev.round},
            "status": ev.status, "error": ev.message or None, "duration": ev.wall_time, "inputs": ev.x}


def evaluation_from_record(study, item, record, round: int = 0) -> Evaluation:
    """The recorded evaluation of an ``(index, x)`` item (``round`` when the record has none).

    A record whose inputs differ from the item's point is refused: the study was made with
    other points (another design, or another simulator giving other answers earlier on).
    """
    from .study import plain

    index, x = item
    stored = record["inputs"] or {}
    if stored != json.loads(json.dumps(plain(x), allow_nan=True)):  # as the store keeps it
        raise InputError(f"store {str(study.path)!r} holds evaluation {index} at {stored}, but this run asks for "
                         f"{dict(x)}; the study was made with other points: use a new --store file")
    payload = record["payload"] or {}
    rnd = payload.get("round")
    return Evaluation(int(index), dict(x), dict(payload.get("responses") or {}), record["status"] == "ok",
                      record["error"] or "", float(record["duration"] or 0.0), int(payload.get("attempts", 1)),
                      round if rnd is None else rnd, status=record["status"], resumed=True)
