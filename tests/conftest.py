import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
# benchmarks/ (the robustness and Pareto suites, the benchmark runner) is imported by its tests from the
# project's root, whichever test file runs first or alone
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
