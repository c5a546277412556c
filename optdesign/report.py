"""The reproduction report: thesis values beside computed ones.

A reproduction is a chapter of the report: ``reproduce(out_dir, quick=False) -> dict`` made
with the :func:`reproduction` decorator (which records its heading and its place in the report)
and registered in the entry-point group ``optdesign.reproductions``, so this module knows no
problem by name. The dict has keys ``rows`` (made with :func:`row`), ``summary`` (JSON-ready,
written to ``out_dir/summary.json``) and optionally ``figures`` (paths), ``text`` (markdown) and
``tables`` (``(title, header, rows)`` triples rendered as markdown tables, e.g. the start points
and distinct optima of a multistart study) and ``findings`` (one-sentence answers to open questions
about the model, listed at the top of the report).
:func:`reproduce_all` runs them and writes ``REPORT.md`` and ``reproduction.csv``.

Every row has a kind (:data:`KINDS`); only ``reproduction`` rows, independent predictions of
printed numbers, count toward the headline (``beyond`` rows, which go past the thesis, never do).
A row's tolerance follows from the printed digits of the thesis value unless it states another
basis; a reproduction looser than its print states the computed amount and its source in the
thesis (:func:`widen`).
"""
from __future__ import annotations

import csv
import functools
import math
import os
import re
import time
from pathlib import Path
from typing import Callable

import numpy as np

from .errors import InputError
from .results import write_json

REPRODUCTION_GROUP = "optdesign.reproductions"


class Reproduction:
    """One chapter of the report: a ``reproduce(out_dir, quick=False) -> dict`` function, its
    heading and its ``order`` (smaller first; ties by entry-point name). Calling it runs it."""

    def __init__(self, run: Callable, heading: str, order: float):
        if not callable(run):
            raise InputError(f"a reproduction needs a reproduce(out_dir, quick=False) function, got {run!r}")
        if not isinstance(heading, str) or not heading.strip():
            raise InputError(f"reproduction {getattr(run, '__qualname__', run)!r} needs a non-empty heading")
        if isinstance(order, bool) or not isinstance(order, (int, float)) or not math.isfinite(order):
            raise InputError(f"reproduction {heading!r}: order must be a finite number, got {order!r}")
        self.run, self.heading, self.order = run, heading, float(order)
        functools.update_wrapper(self, run)

    def __call__(self, out_dir, quick: bool = False) -> dict:
        return self.run(out_dir, quick=quick)

    def __repr__(self) -> str:
        return f"Reproduction({self.heading!r}, order={self.order:g})"


def reproduction(heading: str, order: float) -> Callable[[Callable], Reproduction]:
    """Decorator: make ``reproduce(out_dir, quick=False) -> dict`` a report chapter.

    Register the decorated object in the ``optdesign.reproductions`` entry-point group. The thesis
    problems use the chapter number as ``order``.
    """
    return lambda run: Reproduction(run, heading, order)


def reproductions(only: str | None = None) -> dict[str, tuple[str, Reproduction]]:
    """Registered reproductions in report order: name -> (module name, :class:`Reproduction`).

    With ``only``, just that one is imported (an unknown name is an ``od.InputError``).
    """
    from .registry import entry_points, load_entry_point

    registered = entry_points(REPRODUCTION_GROUP)
    if only is not None:
        if only not in registered:
            known = f"choose one of {', '.join(registered)}" if registered else "no reproduction is registered"
            raise InputError(f"unknown reproduction {only!r}; {known}")
        registered = {only: registered[only]}
    found = {}
    for name, ep in registered.items():
        obj = load_entry_point(ep, "reproduction")
        if not isinstance(obj, Reproduction):
            raise InputError(f"reproduction entry point {name!r} ({ep.value}) is a {type(obj).__name__}; "
                             "decorate its reproduce function with @od.reproduction(heading, order)")
        found[name] = (ep.module, obj)
    return dict(sorted(found.items(), key=lambda item: (item[1][1].order, item[0])))


KINDS = ("reproduction", "consistency", "calibration", "self-check", "beyond")
#: the kinds whose row checks something against a computed reference (their basis says what)
CHECKS = ("self-check", "beyond")
STATUSES = ("ok", "differs", "open")
#: the tolerance basis of a row whose tolerance is the thesis's own print
PRINTED = "half a unit in the last printed digit"
COLUMNS = ["source", "quantity", "kind", "thesis", "reference", "ours", "difference", "rel_error", "tolerance",
           "tolerance_basis", "status", "basis", "note"]

_NUMBER = re.compile(r"^[+-]?(\d+)(?:\.(\d*))?(?:[eE]([+-]?\d+))?$")
_FLOAT = r"[0-9]*\.?[0-9]+(?:e[+-]?[0-9]+)?"
#: how the basis of a tolerance looser than the print states its computed amount (see :func:`widen`)
COMPUTED_AMOUNT = re.compile(rf"\(±({_FLOAT}) (beyond the print's ±{_FLOAT}|in all)\)")
#: a place in the thesis: the source a computed basis cites
THESIS_SOURCE = re.compile(r"\b(?:Tables?|Eqs?\.|Secs?\.|Figs?\.)\s*\(?\d")


def printed_precision(text: str) -> float:
    """Half a unit in the last printed digit of a number written as ``text`` (``"6.84"`` -> 0.005,
    ``"25220"`` -> 0.5, ``"3.305e12"`` -> 5e8)."""
    m = _NUMBER.match(str(text).strip().replace(" ", ""))
    if not m:
        raise InputError(f"a thesis value is the number as printed, e.g. '6.84' or '3.305e12'; got {text!r}")
    decimals = len(m.group(2) or "")
    return 0.5 * 10.0 ** (int(m.group(3) or 0) - decimals)


def widen(printed: str, how: str, *, by: float | None = None, to: float | None = None) -> dict:
    """The ``tolerance`` and ``why`` of a :func:`row` looser than its print by a computed amount.

    Parameters
    ----------
    printed : str
        The thesis value as printed.
    how : str
        What was computed, citing its source in the thesis (a Table, Eq., Sec. or Fig.), e.g. "the
        rounding of Table 5.3's Bi° (+-5e-5) times the field-off force".
    by, to : float
        Exactly one: ``by`` is added to half a unit of the last printed digit (a rounded input carried
        through the model, the spread of a fit over the samples the text allows); ``to`` is the whole
        tolerance (a model error the thesis states for this comparison).

    Returns ``{"tolerance": ..., "why": ...}`` to pass on as ``**widen(...)``; the ``why`` ends with the
    amount, "(±a beyond the print's ±h)" or "(±t in all)", which :func:`row` checks against the tolerance.
    """
    if (by is None) == (to is None):
        raise InputError("widen: give the computed amount as by= (added to the print) or to= (the whole tolerance)")
    amount = float(by if to is None else to)
    if not (math.isfinite(amount) and amount >= 0):
        raise InputError(f"widen: the computed amount must be finite and >= 0, got {amount!r}")
    if not THESIS_SOURCE.search(how):
        raise InputError(f"widen: say where in the thesis the basis comes from (a Table, Eq., Sec. or Fig.): {how!r}")
    half = printed_precision(printed)
    if to is None:
        return {"tolerance": half + amount, "why": f"{how} (±{amount:.3g} beyond the print's ±{half:.3g})"}
    return {"tolerance": amount, "why": f"{how} (±{amount:.3g} in all)"}


def computed_basis_error(basis: str, tolerance: float, half: float) -> str:
    """Why ``basis`` does not account for a ``tolerance`` looser than the print's ``half``: "" when it
    states a computed amount (:func:`widen`) that gives this tolerance and cites the thesis."""
    m = COMPUTED_AMOUNT.search(basis)
    if not m:
        return "it states no computed amount: build it with od.widen(printed, how, by=... or to=...)"
    if not THESIS_SOURCE.search(basis):
        return "it cites no source in the thesis (a Table, Eq., Sec. or Fig.)"
    amount = float(m.group(1))
    expected = half + amount if m.group(2).startswith("beyond") else amount
    if abs(tolerance - expected) > 5e-3 * amount + 1e-12 * max(abs(tolerance), 1.0):
        return f"its stated amount gives {expected:.6g}, not the tolerance {tolerance:.6g}"
    return ""


def row(source: str, quantity: str, thesis, ours, tolerance: float | None = None, *, kind: str = "reproduction",
        why: str = "", basis: str = "", reference: float | None = None, relative: bool = False, unit: str = "",
        note: str = "", if_not_ok: str = "") -> dict:
    """One side-by-side line of the report.

    Parameters
    ----------
    source, quantity : str
        Where the thesis prints the value (``"Table 3.3"``) and what it is.
    thesis : str or None
        The value exactly as printed (``"6.84"``): the printed digits set the default tolerance, half a
        unit in the last digit. ``None`` when the thesis prints no number for the quantity; then
        ``reference`` is what the row compares with.
    ours : float or None
        The computed value; ``None`` or NaN (not computable) gives status ``open``.
    tolerance : float, optional
        A tolerance other than the print's (absolute in the row's units, or relative to the
        compared value with ``relative=True``). A tolerance looser than the print needs ``why``: the
        stated model error and its source (e.g. the thesis's own RSM-vs-FE error); for a reproduction
        it is computed, with :func:`widen`. A row without a printed value needs both.
    kind : {"reproduction", "consistency", "calibration", "self-check", "beyond"}
        ``reproduction``: an independent prediction of a printed number (the only kind that counts
        toward the headline). ``consistency``: holds by construction, an input read back, or a formula
        evaluated at the thesis's own intermediate values. ``calibration``: a fitted target.
        ``self-check``: no thesis value, e.g. an integrator against a closed form. ``beyond``: past
        the thesis, a check of something the thesis does not compute (a model with more degrees of
        freedom, an optimal control, a probability); it never has a thesis value.
    basis : str
        What a consistency or calibration row holds by, or what a self-check checks (required for
        those kinds).
    note, if_not_ok : str
        ``note`` is always printed, ``if_not_ok`` only when the status is not ``ok``; a row that is not
        ``ok`` needs one of them.

    Returns a dict with the columns of :data:`COLUMNS` plus the numbers behind them.
    """
    if kind not in KINDS:
        raise InputError(f"row {source} / {quantity}: kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if kind != "reproduction" and not basis.strip():
        raise InputError(f"row {source} / {quantity} is a {kind} row and needs a basis: what it "
                         f"{'checks' if kind in CHECKS else 'holds by'}")
    if kind == "beyond" and thesis is not None:
        raise InputError(f"row {source} / {quantity} goes beyond the thesis and has no thesis value; compare with "
                         "a computed reference= and state its tolerance and why")
    if thesis is not None:
        if not isinstance(thesis, str):
            raise InputError(f"row {source} / {quantity}: give the thesis value as printed (a string such as "
                             f"'6.84'), not {thesis!r}, so that its tolerance follows from its digits")
        if reference is not None:
            raise InputError(f"row {source} / {quantity}: give a printed thesis value or a reference, not both")
        target, half = float(thesis.replace(" ", "")), printed_precision(thesis)
    else:
        if kind == "reproduction":
            raise InputError(f"row {source} / {quantity}: a reproduction predicts a printed number; a row without "
                             "a thesis value is a consistency, calibration, self-check or beyond row with a "
                             "reference")
        target, half = (None if reference is None else float(reference)), None
        if tolerance is None or not why.strip():
            raise InputError(f"row {source} / {quantity} has no printed value: give its tolerance and why")
    if tolerance is None:
        tol = half
    else:
        tol = float(tolerance) * (abs(target) if relative and target is not None else 1.0)
        if not (tol >= 0 and math.isfinite(tol)):
            raise InputError(f"row {source} / {quantity}: tolerance must be finite and >= 0, got {tolerance!r}")
    looser = half is None or tol > half * (1 + 1e-9)
    if looser and not why.strip():
        raise InputError(f"row {source} / {quantity}: tolerance {tol:.6g} is looser than the print ({half:.6g}); "
                         "state why (the model error and its source)")
    if looser and kind == "reproduction" and (problem := computed_basis_error(why, tol, half)):
        raise InputError(f"row {source} / {quantity}: tolerance {tol:.6g} is looser than the print ({half:.6g}) "
                         f"and its basis does not say how it was computed: {problem}")
    o = None if ours is None else float(ours)
    if target is None or o is None or not math.isfinite(o):
        status, diff, err = "open", None, None
    else:
        diff = o - target
        err = abs(diff) / abs(target) if target != 0 else None
        status = "ok" if abs(diff) <= tol * (1 + 1e-12) else "differs"
    basis_text = why.strip() if looser else PRINTED
    parts = [note] if note else []
    if status != "ok" and if_not_ok:
        parts.append(if_not_ok)
    if looser:
        parts.append(f"tolerance: {why.strip()}")
    if status != "ok" and not (note or if_not_ok):
        raise InputError(f"row {source} / {quantity} is {status} and needs a note explaining why")
    return {"source": source, "quantity": quantity + (f" [{unit}]" if unit else ""), "kind": kind,
            "thesis": "" if thesis is None else thesis.strip(), "reference": None if thesis is not None else target,
            "target": target, "ours": o, "difference": diff, "rel_error": err, "tolerance": tol,
            "tolerance_basis": basis_text, "status": status, "basis": basis.strip(), "note": "; ".join(parts)}


def counts(rows: list[dict]) -> dict:
    """Rows by kind and status: ``{kind: {status: n}}`` over :data:`KINDS` and :data:`STATUSES`."""
    return {k: {s: sum(r["kind"] == k and r["status"] == s for r in rows) for s in STATUSES} for k in KINDS}


def headline(rows: list[dict]) -> str:
    """The report's headline: the reproduction rows (independent predictions of printed numbers) only."""
    c = counts(rows)["reproduction"]
    n = sum(c.values())
    return (f"{n} reproduction rows (independent predictions of printed thesis numbers): {c['ok']} ok "
            f"({100 * c['ok'] / max(n, 1):.0f} %), {c['differs']} differ, {c['open']} open; "
            f"{len(rows) - n} further rows are consistency, calibration, self-check or beyond-the-thesis rows")


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def markdown_table(header, rows) -> str:
    """A markdown table; floats are printed with 6 significant digits."""
    out = ["| " + " | ".join(map(str, header)) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(_fmt(v) if isinstance(v, float) else str(v) for v in r) + " |")
    return "\n".join(out)


def write_csv(rows: list[dict], path: Path) -> Path:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r.get(k)) for k in COLUMNS})
    return path


def read_csv(path) -> list[dict]:
    with Path(path).open() as fh:
        return list(csv.DictReader(fh))


def reproduce_all(out="results", only: str | None = None, quick: bool = False, progress: bool | None = None) -> dict:
    """Run every registered reproduction (or ``only`` one) and write the report files."""
    out = Path(out)
    registered = reproductions(only)
    out.mkdir(parents=True, exist_ok=True)
    sections, all_rows = [], []
    t_all = time.perf_counter()
    for name, (_, chapter) in registered.items():
        t0 = time.perf_counter()
        res = chapter(out / name, quick=quick)
        wall = time.perf_counter() - t0
        summary = dict(res.get("summary", {}))
        summary.setdefault("problem", name)
        summary["wall_time"] = wall
        summary["rows"] = res["rows"]
        write_json(summary, out / name / "summary.json")
        sections.append((name, chapter.heading, res, wall))
        all_rows += res["rows"]
    if only is None:
        write_csv(all_rows, out / "reproduction.csv")
        _write_markdown(out / "REPORT.md", sections, all_rows, time.perf_counter() - t_all)
    return {"rows": all_rows, "sections": [s[0] for s in sections]}


def _counts_table(rows: list[dict]) -> str:
    """Counts by kind (rows) and status (columns), with totals."""
    c = counts(rows)
    body = [[k, *(c[k][s] for s in STATUSES), sum(c[k].values())] for k in KINDS]
    body.append(["all", *(sum(c[k][s] for k in KINDS) for s in STATUSES), len(rows)])
    return markdown_table(["kind", *STATUSES, "rows"], body)


def differs_by_source(rows: list[dict]) -> list[list]:
    """The reproduction rows that differ, grouped by thesis source (a table's rows together): ``[source, differ,
    rows, median and largest |difference| / tolerance, median and largest |relative error| in %]``, most
    differing rows first."""
    groups: dict[str, list[dict]] = {}
    for r in rows:
        if r["kind"] == "reproduction":
            groups.setdefault(re.sub(r" row \d+$", "", r["source"]), []).append(r)
    out = []
    for source, rs in groups.items():
        bad = [r for r in rs if r["status"] == "differs"]
        if not bad:
            continue
        ratio = [abs(r["difference"]) / r["tolerance"] if r["tolerance"] > 0 else math.inf for r in bad]
        rel = [100 * r["rel_error"] for r in bad if r["rel_error"] is not None]
        out.append([source, len(bad), len(rs), float(np.median(ratio)), max(ratio),
                    float(np.median(rel)) if rel else math.nan, max(rel) if rel else math.nan])
    return sorted(out, key=lambda g: (-g[1], g[0]))


def _write_markdown(path: Path, sections, rows, wall) -> None:
    lines = ["# optdesign reproduction of the thesis", "",
             "Generated by `optdesign reproduce`; do not edit by hand.", "",
             f"**{headline(rows)}.** Run time {wall:.0f} s.", "",
             _counts_table(rows), "",
             "Kinds: *reproduction* is an independent prediction of a printed number; *consistency* holds by "
             "construction, reads an input back or evaluates a formula at the thesis's own intermediate values; "
             "*calibration* is a fitted target; *self-check* has no thesis value (e.g. an integrator against a "
             "closed form); *beyond* goes past the thesis and checks what it does not compute (never counted in "
             "the headline). The tolerance is half a unit in the last printed digit unless the row states "
             "another basis in its note; a reproduction's looser tolerance states its computed amount and its "
             "source in the thesis (a model error the thesis states, or a printed input's rounding carried "
             "through).", ""]
    differing = differs_by_source(rows)
    if differing:
        lines += ["## Where the reproduction differs", "",
                  "Reproduction rows that differ, by thesis source: how far outside the tolerance (|difference| / "
                  "tolerance) and the relative error. Each row's note in its chapter below says why.", "",
                  markdown_table(["source", "differ", "of rows", "median |diff|/tol", "largest |diff|/tol",
                                  "median |rel. error| %", "largest |rel. error| %"],
                                 [[g[0], g[1], g[2], *(f"{v:.3g}" for v in g[3:])] for g in differing]), ""]
    findings = [(heading, f) for _, heading, res, _ in sections for f in res.get("findings", [])]
    if findings:
        lines += ["## Findings", ""] + [f"- {f} ({heading.split(' - ')[0]})" for heading, f in findings] + [""]
    for name, heading, res, t in sections:
        lines += [f"## {heading}", "", f"Problem `{name}`, {t:.1f} s. Files in `{name}/`. {headline(res['rows'])}.",
                  ""]
        if res.get("text"):
            lines += [res["text"], ""]
        for title, header, body in res.get("tables", []):
            lines += [f"**{title}**", "", markdown_table(header, body), ""]
        lines += ["| source | quantity | kind | thesis | optdesign | difference | tolerance | status | note |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in res["rows"]:
            shown = r["thesis"] or (f"({_fmt(r['reference'])})" if r["reference"] is not None else "")
            diff = "" if r["difference"] is None else f"{r['difference']:.3g}" + (
                f" ({100 * r['rel_error']:.2g} %)" if r["rel_error"] else "")
            note = "; ".join(x for x in (r["basis"] and f"{'checks' if r['kind'] in CHECKS else 'holds by'}: "
                                                        f"{r['basis']}", r["note"]) if x)
            cells = [r["source"], r["quantity"], r["kind"], shown, _fmt(r["ours"]), diff, f"±{r['tolerance']:.3g}",
                     r["status"], note]
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        lines.append("")
        for fig in res.get("figures", []):
            rel = os.path.relpath(Path(fig).resolve(), path.parent.resolve())
            lines += [f"![{Path(fig).stem}]({Path(rel).as_posix()})", ""]
    path.write_text("\n".join(lines) + "\n")
