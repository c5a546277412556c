"""CompiledProblem: a Problem turned into scaled CasADi Functions and solver factories.

Compile once, solve many times. Everything a driver needs is here:

* ``model(x, p) -> (f, g, y, r)``: objectives, constraints, outputs and equation residuals in
  user units, and its mapped (batch) versions for populations, designs and sweeps;
* the scaled NLP ``z -> x = offset + span * z`` (bounded variables land in [0, 1]) with the
  objective divided by its magnitude at a reference point and each constraint by its limit;
* cached ``nlpsol`` objects per (method, objective, epsilon-rows, history) so repeated starts,
  sweep points and generations reuse one solver.

Every derived CasADi object -- solvers, mapped and buffered evaluators, residual, rootfinder and
sensitivity Functions -- is built once and kept by :meth:`CompiledProblem.function` (drivers
that need their own, such as the rootfinder, pass their builder to it), and a problem's compiled
forms are kept in ``problem.derived`` by :func:`compile`: one cache per owning object, which
lives and dies with it.

Drivers never look inside a :class:`~optdesign.problem.Problem`; they take this object.
"""
from __future__ import annotations

import contextlib
import io
import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .errors import InputError
from .problem import Problem

METHODS = ("sqp", "ipopt", "slsqp")
FEAS_TOL = 1e-6  # max scaled constraint violation for an answer to count as feasible
KKT_TOL = 1e-6  # scaled Lagrangian-gradient norm accepted as converged after a benign stop
_BENIGN_STOPS = {"Search_Direction_Becomes_Too_Small", "Solved_To_Acceptable_Level"}
_FRESH_CAP = 512  # sqp solves per solver object before it is rebuilt (see _call_fresh)


@dataclass
class RawSolve:
    """What one NLP solve returns, in user units (filled by :meth:`CompiledProblem.solve_nlp`)."""

    x: np.ndarray
    z: np.ndarray
    f_scaled: float
    solver_success: bool
    status: str
    nit: int
    nfev: int
    wall_time: float
    lam_g: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    history: list[dict] = field(default_factory=list)
    kkt: float = float("nan")


class _IterationRecorder(ca.Callback):
    """nlpsol iteration callback that stores (z, f_scaled, g_scaled) at every iterate."""

    def __init__(self, nx: int, ng: int, npar: int):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.npar = nx, ng, npar
        self.records: list[tuple[np.ndarray, float, np.ndarray]] = []
        self.construct("iteration_recorder", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity.dense(self.npar)

    def eval(self, arg):
        self.records.append((np.array(arg[0], float).ravel(), float(arg[1]), np.array(arg[2], float).ravel()))
        return [0]


def _quiet_options(method: str, verbose: bool) -> dict:
    if method == "sqp":
        qp = {"printLevel": "tabular" if verbose else "none", "error_on_fail": False}
        return {
            "qpsol": "qpoases", "qpsol_options": qp, "error_on_fail": False,
            "print_header": verbose, "print_iteration": verbose, "print_status": verbose,
            "print_time": verbose, "max_iter": 100,
        }
    if method == "ipopt":
        return {
            "ipopt.print_level": 5 if verbose else 0, "print_time": verbose, "ipopt.sb": "yes",
            "error_on_fail": False, "ipopt.max_iter": 500,
        }
    raise InputError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")


def model_calls(stats: dict) -> int:
    """Model evaluations of one nlpsol call from its statistics: every call of the objective and
    constraint values, their gradient and Jacobian, and the Lagrangian Hessian counts one
    (sqpmethod's ``n_call_nlp_fg``, ``n_call_nlp_jac_fg``, ``n_call_nlp_hess_l``; IPOPT's ``n_call_nlp_f``,
    ``n_call_nlp_g``, ``n_call_nlp_grad_f``, ``n_call_nlp_jac_g``, ``n_call_nlp_hess_l``)."""
    return int(sum(v for k, v in stats.items() if k.startswith("n_call_nlp_") and isinstance(v, (int, float))))


def _finite_or(value: float, default: float) -> float:
    return value if math.isfinite(value) else default


class BufferedFunction:
    """A Function mapped over ``n`` points, called through ``Function.buffer()`` on NumPy arrays.

    No DM conversion: each input is a C-ordered (n, k) array (a column-major (k, n) CasADi
    matrix), each output is returned as (n, rows), or as (n, rows, cols) where ``matrix[i]``. The
    Function's outputs must be dense. The buffer and the arrays it points to live as long as this
    object: a collected buffer must never be triggered (it segfaults), so keep the object -- the
    :meth:`CompiledProblem.function` cache does -- not its callable.
    """

    def __init__(self, f: ca.Function, n: int, matrix=(), mapped: ca.Function | None = None):
        # ``mapped``: ``f.map(n)`` built elsewhere (the compiled problem's cached map)
        self.n, self.f = n, f.map(n) if mapped is None else mapped
        self.matrix = [i < len(matrix) and bool(matrix[i]) for i in range(f.n_out())]
        self.args = [np.zeros((n, f.nnz_in(i))) for i in range(f.n_in())]
        self.shapes = [(f.size1_out(i), f.size2_out(i)) for i in range(f.n_out())]
        self.res = [np.zeros((n, r * c)) for r, c in self.shapes]
        self.buf, self.go = self.f.buffer()
        for i, a in enumerate(self.args):
            self.buf.set_arg(i, memoryview(a))
        for i, a in enumerate(self.res):
            self.buf.set_res(i, memoryview(a))

    def __call__(self, *args) -> list[np.ndarray]:
        """Outputs at the inputs ``args`` (an input given as None keeps its previous value)."""
        for a, v in zip(self.args, args):
            if v is not None:
                a[:] = v
        self.go()
        # a (rows, cols) output of point k is stored column by column: [k, col, row]
        return [r.reshape(self.n, c, rows).transpose(0, 2, 1).copy() if m else r.copy()
                for r, (rows, c), m in zip(self.res, self.shapes, self.matrix)]


class ScaledEvaluation:
    """``Z -> (F, G)``: :meth:`CompiledProblem.evaluate_scaled` at one parameter vector, as a
    picklable executor unit (the executors ship the compiled problem by reference)."""

    def __init__(self, cp: "CompiledProblem", pvec):
        self.cp, self.pvec = cp, np.asarray(pvec, float)

    def __call__(self, Z):
        return self.cp.evaluate_scaled(Z, self.pvec)


class CompiledProblem:
    """A :class:`Problem` compiled into scaled CasADi Functions; build with :func:`compile`.

    Parameters
    ----------
    problem : Problem
    scaling : bool
        Scale variables to O(1), the objective by its magnitude at a reference point and the
        constraints by their limits. ``False`` exists to show why scaling matters.
    """

    def __init__(self, problem: Problem, scaling: bool = True):
        if not isinstance(problem, Problem):
            raise InputError(f"expected an od.Problem, got {type(problem).__name__}")
        if not problem.variables:
            raise InputError(f"problem {problem.name!r} declares no variables; add p.variable(...)")
        self.problem = problem
        self.name = problem.name
        self.kind = problem.kind
        self.scaling = bool(scaling)
        self.variable_names = problem.variable_names
        self.parameter_names = problem.parameter_names
        self.objective_names = [o.name for o in problem.objectives]
        self.senses = [o.sense for o in problem.objectives]
        self.objective_units = [o.unit for o in problem.objectives]
        self.constraint_names = [c.name for c in problem.constraints]
        self.output_names = list(problem.outputs)
        self.equation_names = [e.name for e in problem.equations]
        self.nx, self.np_ = len(self.variable_names), len(self.parameter_names)
        self.lower, self.upper = problem.bounds()
        self.lbg = np.array([c.lower for c in problem.constraints], float)
        self.ubg = np.array([c.upper for c in problem.constraints], float)
        self.param_defaults = np.array([p.default for p in problem.parameters], float)
        #: +1 for a minimised objective, -1 for a maximised one (objective * sign is minimised)
        self.sign = np.array([-1.0 if s == "max" else 1.0 for s in self.senses])

        sym = ca.SX if problem.symbolic == "SX" else ca.MX
        #: the CasADi symbol type of the problem (``ca.SX`` or ``ca.MX``), for Functions built on it
        self.sym = sym
        x = ca.vertcat(*[v.symbol for v in problem.variables])
        p = ca.vertcat(*[q.symbol for q in problem.parameters]) if problem.parameters else sym(0, 1)
        #: stacked variable and parameter symbols, for drivers that build their own Functions
        self.x_symbol, self.p_symbol = x, p
        f = ca.vertcat(*[o.expr for o in problem.objectives]) if problem.objectives else sym(0, 1)
        g = ca.vertcat(*[c.expr for c in problem.constraints]) if problem.constraints else sym(0, 1)
        y = ca.vertcat(*problem.outputs.values()) if problem.outputs else sym(0, 1)
        r = ca.vertcat(*[e.expr for e in problem.equations]) if problem.equations else sym(0, 1)
        #: stacked objective, constraint, output and residual expressions (user units)
        self.expressions = {"f": f, "g": g, "y": y, "r": r}
        #: model(x, p) -> f, g, y, r in user units
        self.model = ca.Function("model", [x, p], [f, g, y, r], ["x", "p"], ["f", "g", "y", "r"])
        self._functions: dict[tuple, Any] = {}  # see function(): every derived CasADi object
        # One stacked output: a single DM -> numpy conversion per point evaluation.
        self._flat = ca.Function("model_flat", [x, p], [ca.vertcat(f, g, y, r)])
        self._splits = np.cumsum([f.numel(), g.numel(), y.numel()])

        # Variable scaling: bounded -> [0, 1]; unbounded -> x = scale * z.
        self.offset = np.zeros(self.nx)
        self.span = np.ones(self.nx)
        if self.scaling:
            for i, v in enumerate(problem.variables):
                if v.bounded and v.upper > v.lower:
                    self.offset[i], self.span[i] = v.lower, v.upper - v.lower
                elif v.scale is not None:
                    self.span[i] = v.scale
                elif math.isfinite(v.lower) or math.isfinite(v.upper):
                    ref = v.lower if math.isfinite(v.lower) else v.upper
                    self.span[i] = max(abs(ref), 1.0)
        self.reference_x = self.to_user(self._reference_z())
        self.gscale = np.ones(len(self.constraint_names))
        if self.scaling and len(self.constraint_names):
            g_ref = np.asarray(self.model(self.reference_x, self.param_defaults)[1], float).ravel()
            for i in range(len(self.gscale)):
                limits = [abs(b) for b in (self.lbg[i], self.ubg[i]) if math.isfinite(b) and b != 0]
                if limits:
                    self.gscale[i] = max(limits)
                elif math.isfinite(g_ref[i]) and abs(g_ref[i]) > 1e-12:
                    self.gscale[i] = abs(g_ref[i])
        self._fresh: dict[tuple, list] = {}  # solver memories checked out by _call_fresh
        self._fscales: dict[tuple, float] = {}
        self._args_cache: tuple | None = None

    @property
    def guess(self):
        """The problem's start point for root finding (``metadata["guess"]``: a dict, a sequence or
        ``guess(params) -> dict``), or None."""
        return self.problem.metadata.get("guess")

    # -- units and parameters ----------------------------------------------------------------
    def _reference_z(self) -> np.ndarray:
        z = np.zeros(self.nx)
        for i in range(self.nx):
            lo, hi = self.lower[i], self.upper[i]
            if math.isfinite(lo) and math.isfinite(hi):
                z[i] = ((lo + hi) / 2 - self.offset[i]) / self.span[i]
            elif math.isfinite(lo):
                z[i] = (lo - self.offset[i]) / self.span[i] + 1.0
            elif math.isfinite(hi):
                z[i] = (hi - self.offset[i]) / self.span[i] - 1.0
        return z

    def to_user(self, z) -> np.ndarray:
        """Scaled variables -> user units (rows are points)."""
        return self.offset + self.span * np.asarray(z, float)

    def to_scaled(self, x) -> np.ndarray:
        """User units -> scaled variables."""
        return (np.asarray(x, float) - self.offset) / self.span

    def x_vector(self, x) -> np.ndarray:
        """A point as a vector in user units from a dict (name -> value) or a sequence."""
        if isinstance(x, dict):
            unknown = sorted(set(x) - set(self.variable_names))
            if unknown:
                raise InputError(f"unknown variable(s) {', '.join(unknown)} for {self.name!r}; "
                                 f"variables are {', '.join(self.variable_names)}")
            missing = [n for n in self.variable_names if n not in x]
            if missing:
                raise InputError(f"point is missing variable(s) {', '.join(missing)}; give all of "
                                 f"{', '.join(self.variable_names)}")
            vec = np.array([float(x[n]) for n in self.variable_names])
        else:
            vec = np.asarray(x, float).ravel()
            if vec.size != self.nx:
                raise InputError(f"point has {vec.size} values, problem {self.name!r} has {self.nx} variables "
                                 f"({', '.join(self.variable_names)})")
        if not np.all(np.isfinite(vec)):
            raise InputError(f"point {vec.tolist()} has non-finite values")
        return vec

    def param_vector(self, params: dict | None = None) -> np.ndarray:
        """Parameter vector from defaults overridden by ``params`` (name -> value)."""
        vec = self.param_defaults.copy()
        for key, value in (params or {}).items():
            if key not in self.parameter_names:
                known = ", ".join(self.parameter_names) or "none"
                raise InputError(f"unknown parameter {key!r} for problem {self.name!r}; known parameters: {known}")
            try:
                val = float(value)
            except (TypeError, ValueError):
                raise InputError(f"parameter {key!r} must be a number, got {value!r}") from None
            if not math.isfinite(val):
                raise InputError(f"parameter {key!r} must be finite, got {val}")
            vec[self.parameter_names.index(key)] = val
        return vec

    def params_dict(self, pvec) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.parameter_names, np.asarray(pvec, float).ravel())}

    def as_dict(self, names, values) -> dict[str, float]:
        return {n: float(v) for n, v in zip(names, np.asarray(values, float).ravel())}

    # -- evaluation --------------------------------------------------------------------------
    def evaluate(self, x, params: dict | None = None, pvec=None) -> dict[str, dict[str, float]]:
        """Objectives, constraints, outputs and residuals at one point, in user units."""
        xv = self.x_vector(x)
        pv = self.param_vector(params) if pvec is None else np.asarray(pvec, float)
        f, g, y, r = np.split(self._flat(xv, pv).full().ravel(), self._splits)
        return {
            "objectives": self.as_dict(self.objective_names, f),
            "constraints": self.as_dict(self.constraint_names, g),
            "outputs": self.as_dict(self.output_names, y),
            "residuals": self.as_dict(self.equation_names, r),
        }

    # -- derived Functions -------------------------------------------------------------------
    def function(self, key: tuple, build):
        """The derived object cached under ``key``, made by ``build()`` on first use.

        The one cache of every CasADi object derived from this problem (solvers, mapped and
        buffered evaluators, residual, rootfinder and sensitivity Functions): it lives as long as
        this CompiledProblem, which keeps a :class:`BufferedFunction`'s buffer alive while its
        callable can still be used. Keys are tuples that start with a name, e.g. ``("newton",)``.
        """
        try:
            return self._functions[key]
        except KeyError:
            value = self._functions[key] = build()
            return value

    def mapped(self, n: int) -> ca.Function:
        """``model`` mapped over ``n`` points (built once per n and cached)."""
        return self.function(("map", n), lambda: self.model.map(n))

    def model_function(self, *outputs: str) -> ca.Function:
        """``(x, p) -> outputs`` (dense, user units); an output is ``"f"``, ``"g"``, ``"y"`` or ``"r"`` (the
        stacked expressions) or a Jacobian such as ``"dr/dx"`` or ``"dr/dp"`` (cached)."""
        def build():
            wrt = {"x": self.x_symbol, "p": self.p_symbol}
            exprs = []
            for name in outputs:
                num, _, den = name.partition("/")  # "d<expression>/d<x or p>"
                exprs.append(ca.jacobian(self.expressions[num[1:]], wrt[den[1:]]) if den else self.expressions[name])
            label = "_".join(o.replace("/", "_") for o in outputs)
            return ca.Function(label, [self.x_symbol, self.p_symbol], [ca.densify(e) for e in exprs], ["x", "p"],
                               [o.replace("/", "_") for o in outputs])

        return self.function(("model", outputs), build)

    def buffered(self, *outputs: str, n: int) -> "BufferedFunction":
        """:meth:`model_function` of ``outputs`` mapped over ``n`` points as a :class:`BufferedFunction`
        (a Jacobian comes back as an (n, rows, cols) array)."""
        return self.function(("buffered", outputs, n), lambda: BufferedFunction(
            self.model_function(*outputs), n, matrix=["/" in o for o in outputs]))

    def evaluate_batch(self, X, params: dict | None = None, P=None, pvec=None) -> dict[str, np.ndarray]:
        """Evaluate many points in one mapped call.

        Parameters
        ----------
        X : array (N, nx)
            Points in user units.
        params : dict, optional
            Parameter overrides shared by all points.
        P : array (N, np), optional
            One parameter vector per point (overrides ``params``).
        pvec : array (np,), optional
            One parameter vector shared by all points (overrides ``params``).

        Returns
        -------
        dict with arrays ``f`` (N, k), ``g`` (N, m), ``y`` (N, outputs), ``r`` (N, equations).
        """
        X = np.atleast_2d(np.asarray(X, float))
        if X.shape[1] != self.nx:
            raise InputError(f"X has {X.shape[1]} columns, expected {self.nx} ({', '.join(self.variable_names)})")
        n = X.shape[0]
        if P is not None:
            pv = np.atleast_2d(np.asarray(P, float)).T
        else:
            pv = (self.param_vector(params) if pvec is None else np.asarray(pvec, float)).reshape(-1, 1)
        out = self.mapped(n)(X.T, pv)
        return {k: np.asarray(v, float).T.reshape(n, -1) for k, v in zip(("f", "g", "y", "r"), out)}

    def evaluate_scaled(self, Z, pvec) -> tuple[np.ndarray, np.ndarray]:
        """Objectives (N, k) and constraints (N, m) at scaled points ``Z`` (N, nx): a GA or NSGA-II
        population in one mapped call.

        :meth:`evaluate_batch` without its conversions: the cached map of N points called through a
        :class:`BufferedFunction` on NumPy arrays (half of a population's evaluation cost was
        numpy <-> DM conversion), or, for a model with sparse outputs, with a contiguous (nx, N) input.
        """
        Z = np.asarray(Z, float)
        n = Z.shape[0]
        mapped = self.mapped(n)
        dense = self.function(("dense model",), lambda: all(
            self.model.sparsity_out(i).is_dense() for i in range(self.model.n_out())))
        if dense:  # through the map's buffer: no numpy <-> DM conversion (half of a population's cost)
            buf = self.function(("population", n), lambda: BufferedFunction(self.model, n, mapped=mapped))
            f, g, _, _ = buf(self.to_user(Z), np.asarray(pvec, float))
            return f, g
        f, g, _, _ = mapped(np.ascontiguousarray(self.to_user(Z).T), np.asarray(pvec, float))
        return np.asarray(f, float).reshape(-1, n).T, np.asarray(g, float).reshape(-1, n).T

    def violation(self, g, x=None) -> np.ndarray:
        """Per-constraint violation in user units (>= 0) for g of shape (m,) or (N, m)."""
        g = np.asarray(g, float)
        return np.maximum(np.maximum(self.lbg - g, g - self.ubg), 0.0)

    def scaled_violation(self, g, x=None) -> np.ndarray:
        """Max violation of constraints (divided by their scale) and bounds (scaled), per point."""
        g = np.atleast_2d(np.asarray(g, float))
        v = self.violation(g) / self.gscale if g.shape[1] else np.zeros((g.shape[0], 0))
        v = np.where(np.isnan(g), np.inf, v) if g.shape[1] else v
        vmax = v.max(axis=1) if v.shape[1] else np.zeros(g.shape[0])
        if x is not None:
            X = np.atleast_2d(np.asarray(x, float))
            bv = np.maximum(np.maximum(self.lower - X, X - self.upper), 0.0) / self.span
            vmax = np.maximum(vmax, bv.max(axis=1))
        return vmax

    def deb_keys(self, F, G, sign):
        """Deb's feasibility rules on a population, as arrays (GA and NSGA-II share them).

        Returns the objectives to minimise (``F * sign``), the violation key (0 when feasible,
        else the total scaled violation: feasible beats infeasible, less violation wins), the
        max scaled violation and the feasible flags. A NaN constraint or a non-finite objective
        counts as infinitely violated.
        """
        Fm = np.asarray(F, float) * sign
        G = np.atleast_2d(np.asarray(G, float))
        n = Fm.shape[0]
        if G.shape[1]:
            v = np.where(np.isnan(G), np.inf, self.violation(G) / self.gscale)
            vsum, vmax = v.sum(axis=1), v.max(axis=1)
        else:
            vsum = vmax = np.zeros(n)
        bad = ~np.isfinite(Fm) if Fm.ndim == 1 else ~np.all(np.isfinite(Fm), axis=1)
        vsum, vmax = np.where(bad, np.inf, vsum), np.where(bad, np.inf, vmax)
        feasible = vmax <= FEAS_TOL
        return Fm, np.where(feasible, 0.0, vsum), vmax, feasible

    # -- the scaled NLP ----------------------------------------------------------------------
    def objective_scale(self, pvec, objective: int = 0) -> float:
        """|f| at the reference point (1 if that is zero or not finite)."""
        if not self.scaling or not self.objective_names:
            return 1.0
        key = (np.asarray(pvec, float).tobytes(), objective)
        if key not in self._fscales:
            f = np.asarray(self.model(self.reference_x, pvec)[0], float).ravel()[objective]
            self._fscales[key] = float(abs(f)) if math.isfinite(f) and abs(f) > 1e-12 else 1.0
        return self._fscales[key]

    def check_objective(self, objective) -> int:
        """The index of an objective given by index or name (:class:`InputError` if unknown or if there is none)."""
        if not self.objective_names:
            raise InputError(f"problem {self.name!r} has no objective; add p.minimize(...) or p.maximize(...), "
                             "or solve its equations with od.solve_root")
        if isinstance(objective, str):
            if objective not in self.objective_names:
                raise InputError(f"unknown objective {objective!r}; objectives are {', '.join(self.objective_names)}")
            return self.objective_names.index(objective)
        if not 0 <= int(objective) < len(self.objective_names):
            raise InputError(f"objective index {objective} out of range 0..{len(self.objective_names) - 1}")
        return int(objective)

    def nlp(self, objective: int = 0, epsilon: bool | str = False) -> dict:
        """The scaled NLP dict for nlpsol.

        ``p`` of the NLP is ``[parameters; objective_scale]``; with ``epsilon`` the other
        objectives (in minimisation sense, divided by their own scale) are appended to ``g``.
        With ``epsilon="direction"`` the NLP is the direction (Pascoletti-Serafini) form of
        every objective: variables ``[z; t]``, minimise ``t``, rows ``sign_i f_i / s_i - r_i t``
        (bounded above by ``a_i`` per solve), ``p = [parameters; objective_scale; s; r]``.
        """
        z = self.sym.sym("z", self.nx)
        fs = self.sym.sym("fscale")
        ps = self.sym.sym("p", self.np_)
        x = ca.DM(self.offset) + ca.DM(self.span) * z
        f, g, _, _ = self.model(x, ps)
        obj = float(self.sign[objective]) * f[objective] / fs
        gs = g / ca.DM(self.gscale) if g.numel() else g
        rows = [gs]
        if epsilon == "direction":
            k = len(self.objective_names)
            t, es, rs = self.sym.sym("t"), self.sym.sym("escale", k), self.sym.sym("r", k)
            rows += [float(self.sign[i]) * f[i] / es[i] - rs[i] * t for i in range(k)]
            return {"x": ca.vertcat(z, t), "p": ca.vertcat(ps, fs, es, rs), "f": t, "g": ca.vertcat(*rows)}
        if epsilon:
            others = [i for i in range(len(self.objective_names)) if i != objective]
            es = self.sym.sym("escale", len(others))
            rows += [float(self.sign[i]) * f[i] / es[k] for k, i in enumerate(others)]
            pp = ca.vertcat(ps, fs, es)
        else:
            pp = ca.vertcat(ps, fs)
        return {"x": z, "p": pp, "f": obj, "g": ca.vertcat(*rows)}

    def solver(self, method: str = "sqp", objective: int = 0, epsilon: bool = False, history: bool = False,
               verbose: bool = False, options: dict | None = None):
        """The cached nlpsol for this configuration (built on first use)."""
        return self._nlpsol((method, objective, epsilon, history, verbose, tuple(sorted((options or {}).items()))))[0]

    @property
    def solvers(self) -> dict:
        """The nlpsol objects built so far, by configuration (method, objective, epsilon, history, ...)."""
        return {k[1:]: v[0] for k, v in self._functions.items() if k[0] == "nlpsol"}

    def _nlpsol(self, key: tuple) -> tuple:
        """(solver, iteration recorder or None) of a solver configuration, built once."""
        return self.function(("nlpsol",) + key, lambda: self._build_nlpsol(*key))

    def _build_nlpsol(self, method, objective, epsilon, history, verbose, options) -> tuple:
        opts = _quiet_options(method, verbose)
        opts.update(dict(options))
        nlp = self.nlp(objective, epsilon)
        rec = None
        if history:
            rec = _IterationRecorder(nlp["x"].numel(), nlp["g"].numel(), nlp["p"].numel())
            opts["iteration_callback"] = rec
        plugin = "sqpmethod" if method == "sqp" else method
        sink = io.StringIO()
        # qpOASES prints its licence banner on construction whatever its options.
        with contextlib.redirect_stdout(sink):
            solver = ca.nlpsol(f"nlp_{method}", plugin, nlp, opts)
        return solver, rec

    def scaled_functions(self, objective: int = 0):
        """Functions ``(z, p) -> f, grad f, g, jac g`` of the scaled NLP (for SciPy drivers)."""
        def build():
            nlp = self.nlp(objective)
            z, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
            return ca.Function("scaled", [z, p], [f, ca.gradient(f, z), g, ca.jacobian(g, z)],
                               ["z", "p"], ["f", "grad_f", "g", "jac_g"])

        return self.function(("scaled", objective), build)

    def z_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.to_scaled(self.lower), self.to_scaled(self.upper)

    def solve_nlp(self, x0, pvec, method: str = "sqp", objective: int = 0, history: bool = False,
                  epsilon_upper=None, verbose: bool = False, options: dict | None = None,
                  fallback: str | None = "ipopt", direction=None) -> RawSolve:
        """Solve the scaled NLP from ``x0`` (user units) and return a :class:`RawSolve`.

        ``epsilon_upper`` (values in user units of the other objectives, in their declared
        sense) turns on the epsilon-constraint rows: minimised objectives are bounded above,
        maximised ones below. ``direction = (a, r, s)`` (arrays with one value per objective)
        solves instead the direction form of :meth:`nlp`: minimise ``t`` with every objective
        ``sign_i f_i / s_i <= a_i + r_i t`` (``f_scaled`` is then ``t``). When an SQP solve fails
        with an infeasible answer, ``fallback`` (IPOPT, whose restoration phase finds the
        least-infeasible point) is tried from the same start and the better of the two answers is
        kept; ``status`` says so.
        """
        raw = self._solve_nlp(x0, pvec, method, objective, history, epsilon_upper, verbose, options, direction)
        if method != "sqp" or fallback is None or raw.solver_success:
            return raw
        if self._raw_violation(raw, pvec, epsilon_upper, objective) <= FEAS_TOL:
            return raw
        alt = self._solve_nlp(x0, pvec, fallback, objective, history, epsilon_upper, False, None, direction)
        better = alt.solver_success or (self._raw_violation(alt, pvec, epsilon_upper, objective)
                                        < self._raw_violation(raw, pvec, epsilon_upper, objective))
        if better:
            alt.status = f"{alt.status} ({fallback} after sqp: {raw.status})"
            alt.nit += raw.nit
            alt.nfev += raw.nfev
            alt.wall_time += raw.wall_time
            return alt
        return raw

    def _raw_violation(self, raw: RawSolve, pvec, epsilon_upper, objective) -> float:
        g = np.asarray(self.model(raw.x, pvec)[1], float).ravel()
        v = float(self.scaled_violation(g, raw.x)[0]) if self.nx else 0.0
        return v if math.isfinite(v) else math.inf

    def _solve_nlp(self, x0, pvec, method, objective, history, epsilon_upper, verbose, options,
                   direction=None) -> RawSolve:
        if method not in METHODS:
            raise InputError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
        objective = self.check_objective(objective)
        z0 = np.clip(self.to_scaled(self.x_vector(x0)), *self.z_bounds())
        pvec = np.asarray(pvec, float)
        fscale = self.objective_scale(pvec, objective)
        if method == "slsqp":
            if epsilon_upper is not None or direction is not None:
                raise InputError("epsilon and direction constraints are supported with method 'sqp' or 'ipopt'")
            return self._solve_slsqp(z0, pvec, fscale, objective, history)
        epsilon = epsilon_upper is not None
        lbg, ubg = self.lbg / self.gscale, self.ubg / self.gscale
        pnlp = np.concatenate([pvec, [fscale]])
        zl, zu = self.z_bounds()
        if direction is not None:
            k = len(self.objective_names)
            a, r, scale = (np.asarray(v, float).ravel() for v in direction)
            if not a.size == r.size == scale.size == k:
                raise InputError(f"direction needs (a, r, s) with {k} value(s) each, one per objective")
            epsilon = "direction"
            lbg, ubg = np.concatenate([lbg, np.full(k, -np.inf)]), np.concatenate([ubg, a])
            pnlp = np.concatenate([pnlp, scale, r])
            q0 = self.sign * np.asarray(self.model(self.to_user(z0), pvec)[0], float).ravel() / scale
            up = r > 0
            t0 = float(np.max((q0[up] - a[up]) / r[up])) if up.any() else 0.0
            z0 = np.append(z0, t0 if math.isfinite(t0) else 0.0)  # the start is feasible in t
            zl, zu = np.append(zl, -np.inf), np.append(zu, np.inf)
        elif epsilon:
            others = [i for i in range(len(self.objective_names)) if i != objective]
            eps = np.asarray(epsilon_upper, float).ravel()
            if eps.size != len(others):
                raise InputError(f"epsilon_upper needs {len(others)} value(s), one per other objective")
            escale = np.array([self.objective_scale(pvec, i) for i in others])
            lbg = np.concatenate([lbg, np.full(len(others), -np.inf)])
            ubg = np.concatenate([ubg, self.sign[others] * eps / escale])
            pnlp = np.concatenate([pnlp, escale])
        key = (method, objective, epsilon, history, verbose, tuple(sorted((options or {}).items())))
        solver, rec = self._nlpsol(key)
        if rec is not None:
            rec.records.clear()
        t0 = time.perf_counter()
        sink = io.StringIO()
        with contextlib.redirect_stdout(sink) if not verbose else contextlib.nullcontext():
            if method == "sqp":
                sol, stats = self._call_fresh(key, solver, {"x0": z0, "p": pnlp, "lbx": zl, "ubx": zu,
                                                            "lbg": lbg, "ubg": ubg})
            else:
                sol = solver.call(dict(self._constant_args(pnlp, zl, zu, lbg, ubg), x0=ca.DM(z0)))
                stats = None
        wall = time.perf_counter() - t0
        stats = solver.stats() if stats is None else stats
        xn = np.asarray(sol["x"], float).ravel()
        # Bounds are hard for the user: a failed QP can leave sqpmethod outside them.
        z = np.clip(xn[:self.nx], *self.z_bounds())
        nfev = model_calls(stats)
        raw = RawSolve(
            x=self.to_user(z), z=z, f_scaled=float(sol["f"]), solver_success=bool(stats.get("success", False)),
            status=str(stats.get("return_status", "unknown")), nit=int(stats.get("iter_count", 0)), nfev=nfev,
            wall_time=wall, lam_g=np.asarray(sol["lam_g"], float).ravel(), lam_x=np.asarray(sol["lam_x"], float).ravel(),
        )
        if not raw.solver_success and raw.status in _BENIGN_STOPS:
            # sqpmethod stops with a zero step at a vertex optimum before its multipliers settle;
            # a first-order certificate with fresh multipliers tells convergence from failure.
            raw.kkt = self.kkt_certificate(np.concatenate([z, xn[self.nx:]]), pnlp, lbg, ubg, objective, epsilon)
            raw.nfev += 1  # the certificate's gradient and Jacobian call
            raw.solver_success = raw.kkt <= KKT_TOL
        if rec is not None:
            raw.history = self._history_rows(rec.records, pvec, fscale, objective)
        return raw

    def _call_fresh(self, key, solver, args: dict) -> tuple[dict, dict]:
        """Evaluate ``solver`` in a memory no solve has used; returns (outputs, stats).

        qpOASES hot-starts every QP from the working set the previous call left in the solver's
        memory, so an sqpmethod answer would depend on which solves ran before it -- on the
        order of starts, the executor, and where a study was resumed. Each call gets its own
        FunctionBuffer (a newly allocated memory, ~2 KB); the buffers are kept (a released
        memory would be reused dirty) and the solver is rebuilt after ``_FRESH_CAP`` calls.
        """
        held = self._fresh.setdefault(key, [])
        lay_in, lay_out = self.function(("layout",) + key, lambda: (
            [(n, solver.nnz_in(i), float(solver.default_in(i))) for i, n in enumerate(solver.name_in())],
            [(n, solver.nnz_out(i)) for i, n in enumerate(solver.name_out())]))
        buf, run = solver.buffer()
        ins = []
        for i, (name, n, default) in enumerate(lay_in):
            value = args.get(name)
            arr = np.full(n, default) if value is None else np.asarray(value, float).ravel()
            arr = np.ascontiguousarray(np.broadcast_to(arr, (n,)) if arr.size == 1 and n != 1 else arr, float)
            buf.set_arg(i, memoryview(arr))
            ins.append(arr)
        outs = {}
        for i, (name, n) in enumerate(lay_out):
            outs[name] = np.zeros(n)
            buf.set_res(i, memoryview(outs[name]))
        run()
        stats = buf.stats()
        held.append((buf, run, ins, outs))  # keep the memory checked out (and the arrays it points to)
        if len(held) >= _FRESH_CAP:
            self._functions.pop(("nlpsol",) + key, None)
            self._fresh.pop(key, None)
        outs["f"] = float(outs["f"][0]) if outs["f"].size else float("nan")
        return outs, stats

    def _constant_args(self, pnlp, zl, zu, lbg, ubg) -> dict:
        """Solver inputs other than x0 as DMs, converted once and reused while they repeat
        (numpy -> DM conversion costs about a third of a small SQP solve)."""
        key = tuple(np.asarray(a, float).tobytes() for a in (pnlp, zl, zu, lbg, ubg))
        if self._args_cache is None or self._args_cache[0] != key:
            self._args_cache = (key, {"p": ca.DM(pnlp), "lbx": ca.DM(zl), "ubx": ca.DM(zu),
                                      "lbg": ca.DM(lbg), "ubg": ca.DM(ubg)})
        return self._args_cache[1]

    def kkt_residual(self, z, pnlp, lam_g, lam_x, objective: int = 0, epsilon: bool = False) -> float:
        """Inf-norm of the scaled Lagrangian gradient grad f + J' lam_g + lam_x."""
        def build():
            nlp = self.nlp(objective, epsilon)
            lg = self.sym.sym("lam_g", nlp["g"].numel())
            lx = self.sym.sym("lam_x", nlp["x"].numel())
            lag = nlp["f"] + ca.dot(lg, nlp["g"]) if nlp["g"].numel() else nlp["f"]
            return ca.Function("kkt", [nlp["x"], nlp["p"], lg, lx], [ca.gradient(lag, nlp["x"]) + lx])

        out = np.asarray(self.function(("kkt", objective, epsilon), build)(z, pnlp, lam_g, lam_x), float).ravel()
        return float(np.max(np.abs(out))) if out.size else 0.0

    def stationarity(self, x, pvec, objective: int = 0, epsilon_upper=None) -> float:
        """First-order residual (:meth:`kkt_certificate`) of the scaled NLP at the point ``x`` (user
        units), with the epsilon rows of ``epsilon_upper`` (declared sense) when given: near zero
        where no local step improves the objective without leaving the constraints."""
        pvec = np.asarray(pvec, float)
        z = np.clip(self.to_scaled(self.x_vector(x)), *self.z_bounds())
        lbg, ubg = self.lbg / self.gscale, self.ubg / self.gscale
        pnlp = np.concatenate([pvec, [self.objective_scale(pvec, objective)]])
        if epsilon_upper is not None:
            others = [i for i in range(len(self.objective_names)) if i != objective]
            escale = np.array([self.objective_scale(pvec, i) for i in others])
            lbg = np.concatenate([lbg, np.full(len(others), -np.inf)])
            ubg = np.concatenate([ubg, self.sign[others] * np.asarray(epsilon_upper, float) / escale])
            pnlp = np.concatenate([pnlp, escale])
        return self.kkt_certificate(z, pnlp, lbg, ubg, objective, epsilon_upper is not None)

    def kkt_certificate(self, z, pnlp, lbg, ubg, objective: int = 0, epsilon: bool = False,
                        active_tol: float = 1e-7) -> float:
        """Smallest first-order residual over non-negative multipliers of the active set.

        Solves ``min ||grad f + sum lam_i grad a_i||`` for ``lam >= 0`` (NNLS) where the ``a_i``
        are the active constraint and bound rows at ``z``; a value near zero certifies a KKT point.
        """
        from scipy.optimize import nnls

        def build():
            nlp = self.nlp(objective, epsilon)
            return ca.Function("cert", [nlp["x"], nlp["p"]],
                               [ca.gradient(nlp["f"], nlp["x"]), nlp["g"], ca.jacobian(nlp["g"], nlp["x"])])

        gf, g, jg = (np.asarray(v, float) for v in self.function(("cert", objective, epsilon), build)(z, pnlp))
        gf, g = gf.ravel(), g.ravel()
        jg = jg.reshape(g.size, len(z))
        cols = []
        for i in range(g.size):
            if lbg[i] == ubg[i]:
                cols += [jg[i], -jg[i]]
            # (an infinite side is never active: inf <= tol * inf would say it is)
            elif math.isfinite(ubg[i]) and abs(g[i] - ubg[i]) <= active_tol * max(1.0, abs(ubg[i])):
                cols.append(jg[i])
            elif math.isfinite(lbg[i]) and abs(g[i] - lbg[i]) <= active_tol * max(1.0, abs(lbg[i])):
                cols.append(-jg[i])
        zl, zu = self.z_bounds()
        n = len(z)  # the NLP's variables: z, and t of the direction form (unbounded)
        zl, zu = np.append(zl, np.full(n - self.nx, -np.inf)), np.append(zu, np.full(n - self.nx, np.inf))
        for i in range(n):
            e = np.zeros(n)
            e[i] = 1.0
            if abs(z[i] - zu[i]) <= active_tol:
                cols.append(e)
            elif abs(z[i] - zl[i]) <= active_tol:
                cols.append(-e)
        if not cols:
            return float(np.max(np.abs(gf)))
        _, resid = nnls(np.array(cols).T, -gf)
        return float(resid)

    def _history_rows(self, records, pvec, fscale, objective) -> list[dict]:
        """Iteration records -> rows in user units (objective in its declared sense)."""
        rows, prev = [], None
        ng = len(self.constraint_names)
        for k, (z, f_scaled, g_scaled) in enumerate(records):
            z = z[:self.nx]
            x = self.to_user(z)
            g = g_scaled[:ng] * self.gscale
            row = {"iteration": k, "objective": float(self.sign[objective] * f_scaled * fscale),
                   "max_violation": float(self.violation(g).max()) if ng else 0.0,
                   "step": float(np.max(np.abs(z - prev))) if prev is not None else float("nan")}
            row.update({f"x.{n}": float(v) for n, v in zip(self.variable_names, x)})
            rows.append(row)
            prev = z
        return rows

    def _solve_slsqp(self, z0, pvec, fscale, objective, history) -> RawSolve:
        from scipy.optimize import minimize

        F = self.scaled_functions(objective)
        pnlp = np.concatenate([pvec, [fscale]])
        lbg, ubg = self.lbg / self.gscale, self.ubg / self.gscale
        records, counter = [], {"n": 0}

        def evaluate(z):
            counter["n"] += 1
            f, gf, g, jg = F(z, pnlp)
            return float(f), np.asarray(gf, float).ravel(), np.asarray(g, float).ravel(), np.asarray(jg, float)

        cons = []
        for i in range(len(lbg)):
            if lbg[i] == ubg[i]:
                cons.append({"type": "eq", "fun": lambda z, i=i: evaluate(z)[2][i] - lbg[i],
                             "jac": lambda z, i=i: evaluate(z)[3][i]})
                continue
            if math.isfinite(ubg[i]):
                cons.append({"type": "ineq", "fun": lambda z, i=i: ubg[i] - evaluate(z)[2][i],
                             "jac": lambda z, i=i: -evaluate(z)[3][i]})
            if math.isfinite(lbg[i]):
                cons.append({"type": "ineq", "fun": lambda z, i=i: evaluate(z)[2][i] - lbg[i],
                             "jac": lambda z, i=i: evaluate(z)[3][i]})
        zl, zu = self.z_bounds()
        bounds = [(_finite_or(a, None) if math.isfinite(a) else None, b if math.isfinite(b) else None)
                  for a, b in zip(zl, zu)]

        def callback(zk):
            f, _, g, _ = evaluate(zk)
            records.append((np.array(zk, float), f, g))

        if history:
            f0, _, g0, _ = evaluate(z0)
            records.append((z0.copy(), f0, g0))
        t0 = time.perf_counter()
        res = minimize(lambda z: evaluate(z)[0], z0, jac=lambda z: evaluate(z)[1], method="SLSQP",
                       bounds=bounds, constraints=cons, callback=callback if history else None,
                       options={"maxiter": 200, "ftol": 1e-10})
        wall = time.perf_counter() - t0
        z = np.asarray(res.x, float)
        raw = RawSolve(x=self.to_user(z), z=z, f_scaled=float(res.fun), solver_success=bool(res.success),
                       status=str(res.message), nit=int(res.nit), nfev=counter["n"], wall_time=wall)
        if history:
            raw.history = self._history_rows(records, pvec, fscale, objective)
        return raw

    def __repr__(self) -> str:
        return f"CompiledProblem({self.name!r}, nx={self.nx}, scaling={self.scaling})"


def compile(problem, scaling: bool = True) -> CompiledProblem:  # noqa: A001 - public API name
    """Compile a :class:`Problem` (or return a :class:`CompiledProblem` unchanged)."""
    if isinstance(problem, CompiledProblem):
        if problem.scaling == bool(scaling):
            return problem
        problem = problem.problem
    if not isinstance(problem, Problem):
        raise InputError(f"expected an od.Problem, got {type(problem).__name__}")
    cache = problem.derived.setdefault("compiled", {})
    key = (problem.revision, bool(scaling))
    if key not in cache:
        cache.clear()  # a changed declaration makes the old forms stale
        cache[key] = CompiledProblem(problem, scaling=scaling)
    return cache[key]
