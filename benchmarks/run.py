"""Run every benchmark side by side with its peer and report ratios.

    python benchmarks/run.py [--quick] [--json FILE] [--readme README.md]

Each ``benchmarks/bench_*.py`` module exposes ``run(quick=False) -> dict`` with at least
``ours``, ``baseline``, ``ratio``, ``unit`` and ``notes`` (and optionally ``name`` and
``target``). ``--readme`` rewrites the Performance table between its markers in the README.
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

START, END = "<!-- performance:start -->", "<!-- performance:end -->"


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {cpu}, Python {platform.python_version()}"


def run_all(quick: bool = False, only: list[str] | None = None) -> dict:
    entries = {}
    for path in sorted(HERE.glob("bench_*.py")):
        name = path.stem
        if only and name not in only:
            continue
        module = importlib.import_module(f"benchmarks.{name}")
        t0 = time.perf_counter()
        try:
            result = module.run(quick=quick)
        except ImportError as exc:  # an optional peer (pymoo, dask) is missing
            result = {"skipped": f"{type(exc).__name__}: {exc}"}
        results = result if isinstance(result, list) else [result]
        for res in results:
            res["seconds"] = time.perf_counter() - t0
            entries[res.get("name", name)] = res
            print(f"{res.get('name', name)}: " + (f"ratio {res['ratio']:.1f} ({res.get('unit', '')})"
                                                    if "ratio" in res else res.get("skipped", "")), flush=True)
    return {"machine": machine(), "quick": quick, "date": time.strftime("%Y-%m-%d"), "benchmarks": entries}


def table(report: dict) -> str:
    lines = [f"Measured on {report['machine']} ({report['date']}{', quick' if report['quick'] else ''}); "
             "`python benchmarks/run.py --json benchmarks/latest.json --readme README.md` regenerates it.", "",
             "| benchmark | optdesign | peer | ratio | target | notes |", "|---|---|---|---|---|---|"]
    for name, r in report["benchmarks"].items():
        if "ratio" not in r:
            lines.append(f"| {name} | | | | | {r.get('skipped', '')} |")
            continue
        target = f"≥ {r['target']:g}" if r.get("target") else ""
        lines.append(f"| {name} | {r['ours']:.4g} {r.get('unit', '')} | {r['baseline']:.4g} {r.get('unit', '')} | "
                     f"{r['ratio']:.1f}x | {target} | {r.get('notes', '')} |")
    return "\n".join(lines)


def update_readme(readme: Path, report: dict) -> None:
    text = readme.read_text()
    block = f"{START}\n{table(report)}\n{END}"
    if START in text and END in text:
        text = text[: text.index(START)] + block + text[text.index(END) + len(END):]
    else:
        text = text.rstrip() + "\n\n## Performance\n\n" + block + "\n"
    readme.write_text(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller budgets")
    ap.add_argument("--json", metavar="FILE", help="write the report as JSON")
    ap.add_argument("--readme", metavar="README", help="rewrite the README's Performance table")
    ap.add_argument("--only", nargs="*", help="benchmark module names (bench_...)")
    args = ap.parse_args(argv)
    report = run_all(quick=args.quick, only=args.only)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    if args.readme:
        update_readme(Path(args.readme), report)
    print(table(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
