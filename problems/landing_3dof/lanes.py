"""Many drops at once: the integrator step of :func:`.model.peak_tracker` run side by side in SIMD lanes.

A drop is ~1600 steps of a ~3400-operation step. CasADi's fold calls the compiled step once per
step and drop, one number per operation, which leaves the vector units of the processor idle.
Here CasADi's own C code of the step (``Function.generate``) is rewritten so that every
operation acts on :data:`LANES` drops at once (each scalar becomes a short array, each
statement a loop the C compiler vectorises, sin/cos included), and a small C driver folds the
step over the grid for each group of drops. The arithmetic per drop is the generated code's,
operation for operation; ``-ffast-math`` lets the compiler use the vector instructions (vector
min/max, glibc's vector sin/cos) and changes the results at round-off level (the tests compare
them with the fold); the library is linked without the fast-math startup code, so loading it
leaves the process's floating point (subnormal numbers) as it was.

The pieces around the fold stay CasADi Functions evaluated in mapped batches: the per-drop
constants (the Bingham-rule rootfinder included), the first step (``start``) and the peaks and
energies at the end (``tail``), all from :func:`.model.simulator`.
"""
from __future__ import annotations

import ctypes
import functools
import os
import re
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from .model import N_U, RESPONSES, compile_library, model_functions, peak_tracker, simulator

#: drops per SIMD group (8 doubles: two AVX registers, four SSE2 ones; any count works)
LANES = 8
FLAGS = ("-O3", "-ffast-math", "-march=native", "-fopenmp")

_DRIVER = r"""
#include <string.h>
/* fold the step over `steps` steps for n drops; w0, D, u, w1 column-major, one column per drop */
CASADI_SYMBOL_EXPORT int lanes_run(long n, long steps, double h, const double* w0, const double* D,
                                   const double* u, double* w1, int threads) {
  long groups = (n + LANES - 1) / LANES;
#ifdef _OPENMP
  #pragma omp parallel for schedule(dynamic) num_threads(threads)
#endif
  for (long g = 0; g < groups; ++g) {
    double wa[NW * LANES], wb[NW * LANES], Dl[ND * LANES], ul[NU * LANES], hl[LANES];
    for (int l = 0; l < LANES; ++l) {
      long d = g * LANES + l < n ? g * LANES + l : n - 1;   /* a short last group repeats its last drop */
      for (int k = 0; k < NW; ++k) wa[k * LANES + l] = w0[d * NW + k];
      for (int k = 0; k < ND; ++k) Dl[k * LANES + l] = D[d * ND + k];
      for (int k = 0; k < NU; ++k) ul[k * LANES + l] = u[d * NU + k];
      hl[l] = h;
    }
    const casadi_real* arg[4] = {wa, Dl, ul, hl};
    casadi_real* res[1] = {wb};
    for (long s = 0; s < steps; ++s) {
      casadi_f0(arg, res, 0, 0, 0);
      casadi_real* t = (casadi_real*) arg[0]; arg[0] = res[0]; res[0] = t;
    }
    for (int l = 0; l < LANES && g * LANES + l < n; ++l)
      for (int k = 0; k < NW; ++k) w1[(g * LANES + l) * NW + k] = arg[0][k * LANES + l];
  }
  return 0;
}
"""


def lane_source(f: ca.Function, lanes: int = LANES) -> str:
    """C source of ``f`` (an SX Function of dense inputs and outputs) acting on ``lanes`` evaluations
    at once, element k of lane l at ``[k * lanes + l]`` of each argument."""
    with tempfile.TemporaryDirectory() as work:
        cwd = os.getcwd()
        try:
            os.chdir(work)          # CasADi writes generated code to the working directory
            f.generate("lanes.c", {"with_header": False})
        finally:
            os.chdir(cwd)
        code = (Path(work) / "lanes.c").read_text()
    head, rest = code.split("static int casadi_f0(", 1)
    signature, rest = rest.split("\n", 1)
    body, tail = rest.split("\n}\n", 1)
    scalar = re.compile(r"\b(a\d+)\b")
    out = ["  int l;"]
    for line in body.splitlines():
        s = line.strip()
        if s.startswith("casadi_real a"):                                   # the work scalars become lanes
            out.append("  " + scalar.sub(rf"\1[{lanes}]", s))
        elif m := re.fullmatch(r"(a\d+)=arg\[(\d)\]\? arg\[\2\]\[(\d+)\] : 0;", s):
            out.append(f"  for(l=0;l<{lanes};++l) {m[1]}[l]=arg[{m[2]}][{m[3]}*{lanes}+l];")
        elif m := re.fullmatch(r"if \(res\[(\d)\]!=0\) res\[\1\]\[(\d+)\]=(a\d+);", s):
            out.append(f"  for(l=0;l<{lanes};++l) res[{m[1]}][{m[2]}*{lanes}+l]={m[3]}[l];")
        elif m := re.fullmatch(r"(a\d+)=(.*);", s):
            out.append(f"  for(l=0;l<{lanes};++l) {m[1]}[l]=" + scalar.sub(r"\1[l]", m[2]) + ";")
        elif s in ("return 0;", ""):
            out.append(line)
        else:                       # a construct this rewrite does not know: refuse rather than guess
            raise ValueError(f"lane_source: unexpected statement in the generated code: {s!r}")
    # the helpers inline into the loops (fmin/fmax become vector min/max under -ffast-math)
    head = head.replace("casadi_real casadi_", "static inline casadi_real casadi_")
    return head + "static int casadi_f0(" + signature + "\n" + "\n".join(out) + "\n}\n" + tail


@functools.lru_cache(maxsize=1)
def kernel():
    """The compiled driver (``ctypes`` function) or ``None`` without a C compiler."""
    f = peak_tracker()
    nw, nd = f.size1_in(0), f.size1_in(1)
    src = (f"#define LANES {LANES}\n#define NW {nw}\n#define ND {nd}\n#define NU {N_U}\n"
           + lane_source(f) + _DRIVER).encode()
    lib = compile_library(src, "lanes", FLAGS) or compile_library(src, "lanes", FLAGS[:-1])
    if lib is None:
        return None
    run = ctypes.CDLL(str(lib)).lanes_run
    dp = np.ctypeslib.ndpointer(np.float64, flags="C_CONTIGUOUS")
    run.argtypes = [ctypes.c_long, ctypes.c_long, ctypes.c_double, dp, dp, dp, dp, ctypes.c_int]
    run.restype = ctypes.c_int
    return run


@functools.lru_cache(maxsize=16)
def _mapped(steps: int, duration: float, n: int) -> dict:
    sim, fn = simulator(steps, duration), model_functions()
    return {"derived": fn["derived"].map(n), "yield_forces": fn["yield_forces"].map(n),
            "start": sim["start"].map(n), "tail": sim["tail"].map(n), "h": sim["h"],
            "responses": sim["responses"].map(n)}


def responses_batch(x, P, steps: int = 1600, duration: float = 0.4, threads: int = 1, lanes: bool = True):
    """:func:`.model.simulator`'s ``responses`` of ``n`` drops: ``x`` (4 x n) designs, ``P`` (parameters
    x n); returns (len(RESPONSES) x n). ``lanes=False`` (or no C compiler) maps the fold instead."""
    x, P = np.asarray(x, float), np.asarray(P, float)
    n = P.shape[1]
    F = _mapped(int(steps), float(duration), n)
    run = kernel() if lanes else None
    if run is None:
        return np.asarray(F["responses"](x, P), float)
    D = F["derived"](x, P)
    U = F["yield_forces"](D)
    w0 = F["start"](D, P, U)
    cols = lambda a: np.ascontiguousarray(np.asarray(a, float).T)  # noqa: E731  (one drop per row)
    w1 = np.empty_like(cols(w0))
    run(n, int(steps) - 1, F["h"], cols(w0), cols(D), cols(U), w1, int(threads))
    out = np.asarray(F["tail"](w1.T, D, P), float)
    assert out.shape[0] == len(RESPONSES)
    return out
