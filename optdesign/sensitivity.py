"""Parametric sensitivities of a solution by implicit differentiation.

* Root of ``r(x, p) = 0``: ``dx*/dp = -(dr/dx)^-1 dr/dp`` (implicit function theorem).
* KKT point of ``min f(x, p) s.t. g(x, p)``: differentiate the stationarity condition and the
  *active* constraints (strongly active by their multipliers) with respect to ``p``::

      [ H   A' ] [dz/dp ]     [ d(grad_z L)/dp ]
      [ A   0  ] [dlam/dp] = -[ dA/dp          ]

  with ``H`` the Hessian of the Lagrangian. The answer is computed in the scaled variables of
  the compiled NLP and returned in user units.

The Jacobian Functions are built once per compiled problem and kept by it
(:meth:`~optdesign.compiled.CompiledProblem.function`).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

MULTIPLIER_TOL = 1e-8  # |lambda| above this (scaled NLP) marks a constraint or bound as active


def root_jacobians(cp):
    """Function ``(x, p) -> (dr/dx, dr/dp)`` of a compiled equation problem (cached)."""
    return cp.model_function("dr/dx", "dr/dp")


def _as_dict(cp, dxdp) -> dict[str, dict[str, float]]:
    return {xn: {pn: float(dxdp[i, j]) for j, pn in enumerate(cp.parameter_names)}
            for i, xn in enumerate(cp.variable_names)}


def root_sensitivity_matrix(cp, x, pvec) -> np.ndarray:
    """``dx*/dp`` (nx, np) at a root ``x`` (user units); NaN where ``dr/dx`` is singular."""
    jx, jp = (np.asarray(v, float) for v in root_jacobians(cp)(np.asarray(x, float), np.asarray(pvec, float)))
    jx = jx.reshape(cp.nx, cp.nx)
    jp = jp.reshape(cp.nx, cp.np_)
    try:
        if not np.all(np.isfinite(jx)) or np.linalg.cond(jx) > 1e14:
            raise np.linalg.LinAlgError
        return -np.linalg.solve(jx, jp)
    except np.linalg.LinAlgError:
        return np.full((cp.nx, cp.np_), np.nan)


def root_sensitivities(cp, x, pvec) -> dict[str, dict[str, float]]:
    """``{variable: {parameter: dx/dp}}`` at a root, by implicit differentiation."""
    return _as_dict(cp, root_sensitivity_matrix(cp, x, pvec))


def root_sensitivities_batch(cp, X, P) -> np.ndarray:
    """``dx*/dp`` for N roots at once: X (N, nx), P (N, np) -> (N, nx, np); one mapped call."""
    X, P = np.atleast_2d(X), np.atleast_2d(P)
    n = X.shape[0]
    out = np.full((n, cp.nx, cp.np_), np.nan)
    if cp.np_ == 0 or n == 0:
        return out
    jx, jp = cp.buffered("dr/dx", "dr/dp", n=n)(X, P)
    good = np.all(np.isfinite(jx), axis=(1, 2)) & np.all(np.isfinite(jp), axis=(1, 2))
    if good.any():
        det_ok = np.abs(np.linalg.det(jx[good])) > 1e-300
        idx = np.flatnonzero(good)[det_ok]
        if idx.size:
            out[idx] = -np.linalg.solve(jx[idx], jp[idx])
    return out


def kkt_functions(cp, objective: int = 0):
    """Function ``(z, p_nlp, lam_g) -> (H, d grad L/dp, dg/dz, dg/dp)`` of the scaled NLP (cached)."""
    def build():
        nlp = cp.nlp(objective)
        fn = ca.Function("nlp_fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
        z = cp.sym.sym("z", cp.nx)
        ps = cp.sym.sym("p", cp.np_)
        fs = cp.sym.sym("fscale")
        f, g = fn(z, ca.vertcat(ps, fs))
        lam = cp.sym.sym("lam_g", g.numel())
        lag = f + ca.dot(lam, g) if g.numel() else f
        grad = ca.gradient(lag, z)
        return ca.Function("kkt_sens", [z, ca.vertcat(ps, fs), lam],
                           [ca.jacobian(grad, z), ca.jacobian(grad, ps), ca.jacobian(g, z), ca.jacobian(g, ps), g])

    return cp.function(("kkt_sens", objective), build)


def kkt_sensitivity_matrix(cp, raw, pvec, objective: int = 0, lbg=None, ubg=None) -> np.ndarray:
    """``dx*/dp`` (nx, np, user units) at the KKT point of a :class:`RawSolve`.

    Active set: equality rows, inequality rows whose multiplier exceeds ``MULTIPLIER_TOL`` and
    bounds with a non-zero bound multiplier (held fixed: dz_i = 0). NaN if the KKT matrix is
    singular (e.g. degenerate active set).
    """
    if raw.lam_g is None or raw.lam_x is None:
        return np.full((cp.nx, cp.np_), np.nan)
    pvec = np.asarray(pvec, float)
    pnlp = np.concatenate([pvec, [cp.objective_scale(pvec, objective)]])
    layout = cp.layout(objective)
    if layout.epigraph:  # the epigraph variable's KKT rows are not in this system
        return np.full((cp.nx, cp.np_), np.nan)
    lam_g = np.asarray(raw.lam_g, float)[: layout.n_rows]
    try:
        H, Lp, Jg, Jgp, _ = (np.asarray(v, float) for v in kkt_functions(cp, objective)(raw.z, pnlp, lam_g))
    except RuntimeError:
        return np.full((cp.nx, cp.np_), np.nan)
    nx, npar, ng = cp.nx, cp.np_, lam_g.size
    H, Lp = H.reshape(nx, nx), Lp.reshape(nx, npar)
    Jg, Jgp = Jg.reshape(ng, nx), Jgp.reshape(ng, npar)
    lbg = layout.lbg[: layout.n_rows] if lbg is None else lbg
    ubg = layout.ubg[: layout.n_rows] if ubg is None else ubg
    rows_a, rows_p = [], []
    for i in range(ng):
        if lbg[i] == ubg[i] or abs(lam_g[i]) > MULTIPLIER_TOL:
            rows_a.append(Jg[i])
            rows_p.append(Jgp[i])
    for i, lx in enumerate(np.asarray(raw.lam_x, float)[:nx]):
        if abs(lx) > MULTIPLIER_TOL:
            e = np.zeros(nx)
            e[i] = 1.0
            rows_a.append(e)
            rows_p.append(np.zeros(npar))
    na = len(rows_a)
    A = np.array(rows_a).reshape(na, nx)
    Ap = np.array(rows_p).reshape(na, npar)
    K = np.block([[H, A.T], [A, np.zeros((na, na))]])
    rhs = -np.vstack([Lp, Ap])
    try:
        if not np.all(np.isfinite(K)) or np.linalg.cond(K) > 1e14:
            raise np.linalg.LinAlgError
        dz = np.linalg.solve(K, rhs)[:nx]
    except np.linalg.LinAlgError:
        return np.full((nx, npar), np.nan)
    return cp.span[:, None] * dz


def kkt_sensitivities(cp, raw, pvec, objective: int = 0) -> dict[str, dict[str, float]]:
    """``{variable: {parameter: dx*/dp}}`` at an optimum, by implicit differentiation of the KKT system."""
    return _as_dict(cp, kkt_sensitivity_matrix(cp, raw, pvec, objective))
