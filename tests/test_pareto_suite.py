"""The multi-objective suite: declarations equal pymoo's, exact fronts equal the published ones."""
import numpy as np
import pytest

import optdesign as od
from optdesign.results import igd_plus_min, nondominated_mask

pytest.importorskip("pymoo")

from benchmarks.pareto_suite import run as suite_run  # noqa: E402
from benchmarks.pareto_suite.problems import SUITE  # noqa: E402


@pytest.mark.parametrize("name", list(SUITE))
def test_declaration_equals_pymoos(name):
    """Objectives and feasibility of od.Problem and of the pymoo form agree at random points."""
    sp = SUITE[name]
    cp = od.compile(sp.build())
    pm = sp.pymoo()
    assert (pm.n_var, pm.n_obj) == (cp.nx, len(cp.objective_names))
    np.testing.assert_allclose(pm.xl, cp.lower, atol=1e-12)      # (pymoo's TNK starts x2 at 1e-30)
    np.testing.assert_allclose(pm.xu, cp.upper, atol=1e-12)
    rng = np.random.default_rng(7)
    X = cp.lower + (cp.upper - cp.lower) * rng.uniform(1e-3, 1.0, (200, cp.nx))
    ev = cp.evaluate_batch(X)
    F, G = pm.evaluate(X, return_values_of=["F", "G"])
    np.testing.assert_allclose(ev["f"], F, rtol=1e-12, atol=1e-12)
    ours = np.all(cp.violation(ev["g"]) == 0, axis=1) if cp.constraint_names else np.ones(len(X), bool)
    theirs = np.all(np.atleast_2d(G.T).T <= 0, axis=1) if G is not None and np.size(G) else np.ones(len(X), bool)
    assert np.array_equal(ours, theirs)


@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3", "dtlz2", "c2dtlz2", "truss2d"])
def test_exact_front_equals_pymoos(name):
    """Where pymoo computes the exact front itself, every point of its lies on ours."""
    sp = SUITE[name]
    ours, theirs = sp.front(2000), np.atleast_2d(sp.pymoo().pareto_front())
    span = np.ptp(ours, axis=0)
    step = 2e-3 if ours.shape[1] == 2 else 1e-2        # our sampling's spacing: 1/1000, or a 61-division lattice
    assert igd_plus_min(ours / span, theirs / span) < step
    if name.startswith(("dtlz2", "c2dtlz2")):      # and ours lies on the unit sphere
        assert np.allclose(np.linalg.norm(ours, axis=1), 1.0)


@pytest.mark.parametrize("name", list(SUITE))
def test_exact_fronts_are_fronts(name):
    F = SUITE[name].front(500)
    assert len(F) >= 100 and np.all(np.isfinite(F))
    assert nondominated_mask(F).mean() > 0.99


def test_cf2_and_bnh_fronts_by_their_closed_forms():
    F = SUITE["cf2"].front(200)
    s = np.sqrt(F[:, 0])
    assert np.allclose(F[:, 1], 1 - s) and np.all(-np.sin(4 * np.pi * s) >= -1e-12)   # t >= 0 on the front
    gaps = np.diff(np.sort(F[:, 0]))
    assert np.sum(gaps > 0.05) == 2          # three pieces: {0}, [1/16, 1/4], [9/16, 1]
    from problems.binh_korn import REF, true_hypervolume

    from optdesign.results import hypervolume_min

    assert hypervolume_min(SUITE["bnh"].front(20000), REF) == pytest.approx(true_hypervolume(), rel=1e-4)


def test_suite_table_from_a_report():
    report = {"date": "2026-01-01", "quick": True, "problems": [{
        "problem": "bnh", "rows": [
            {"method": "pymoo-nsga2", "hv": 1.0, "hv_exact": 0.99, "igd_plus": 1e-3, "evaluations": 20000,
             "hv_vs_pymoo": 1.0, "evaluations_vs_pymoo": 1.0},
            {"method": "nbi", "hv": 0.995, "hv_exact": 0.985, "igd_plus": 2e-3, "evaluations": 900,
             "hv_vs_pymoo": 0.995, "evaluations_vs_pymoo": 0.045},
            {"method": "epsilon", "error": "ValueError: boom"}],
        "binh_korn_epsilon_40": 0.9888, "binh_korn_nbi_40": 0.9886}]}
    text = suite_run.table(report)
    assert "| bnh | nbi | 0.995 | 0.9850 | 2.00e-03 | 900 | 0.045 |" in text
    assert "raised: ValueError: boom" in text and "epsilon 0.9888, NBI 0.9886" in text
