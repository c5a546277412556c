"""The NumPy population operators against deap's: the same distribution of children for the same
parents, distribution indices and rates (two-sample Kolmogorov-Smirnov tests and moments over
many draws), tournament win rates under Deb's rules, the hall of fame, the Generator state."""
import random

import numpy as np
import pytest
from deap import tools
from scipy import stats

from optdesign.evolution import (HallOfFame, deb_ranks, generator_state, polynomial_mutation, restore_generator,
                                 sbx, sbx_pairs, tournament)

DRAWS = 20000


def deap_draws(operator, parents, draws, seed):
    """``draws`` outcomes of a deap operator applied to fresh copies of ``parents`` (Python's random)."""
    state = random.getstate()
    random.seed(seed)
    try:
        out = []
        for _ in range(draws):
            copies = [list(p) for p in parents]
            operator(*copies)
            out.append(copies)
        return np.array(out)  # (draws, len(parents), nx)
    finally:
        random.setstate(state)


def same_distribution(a, b):
    """Two samples of one gene have the same distribution: a two-sample KS test, the means and the
    variances within 5 standard errors (that of a variance from the sample kurtosis: SBX with a
    small eta has heavy tails), the same share of unchanged genes."""
    assert stats.ks_2samp(a, b).pvalue > 1e-3
    se = np.sqrt(a.var() / a.size + b.var() / b.size)
    assert abs(a.mean() - b.mean()) <= 5 * se + 1e-12
    if a.var() > 0:
        rel_se = np.sqrt((stats.kurtosis(a) + 2) / a.size + (stats.kurtosis(b) + 2) / b.size)
        assert abs(b.var() / a.var() - 1.0) <= 5 * rel_se
    parent = np.bincount(np.unique(a, return_inverse=True)[1]).argmax()   # the most frequent value
    atom = np.unique(a)[parent]
    assert np.mean(a == atom) == pytest.approx(np.mean(b == atom), abs=0.02)   # the atom of unchanged genes


# parents with genes inside the box, at a bound, nearly equal and equal (never crossed)
P1 = np.array([0.20, 0.70, 0.00, 0.95, 0.40, 0.5])
P2 = np.array([0.60, 0.65, 0.50, 0.30, 0.40 + 1e-9, 0.5])


@pytest.mark.parametrize("eta", [2.0, 15.0])
def test_sbx_children_are_distributed_as_deaps(eta):
    ref = deap_draws(lambda a, b: tools.cxSimulatedBinaryBounded(a, b, eta=eta, low=0.0, up=1.0), [P1, P2], DRAWS, 1)
    rng = np.random.default_rng(2)
    c1, c2 = sbx(rng, np.tile(P1, (DRAWS, 1)), np.tile(P2, (DRAWS, 1)), eta)
    for k in range(P1.size):
        same_distribution(ref[:, 0, k], c1[:, k])
        same_distribution(ref[:, 1, k], c2[:, k])
    assert np.all((c1 >= 0) & (c1 <= 1) & (c2 >= 0) & (c2 <= 1))
    assert np.all(c1[:, 5] == 0.5) and np.all(c2[:, 5] == 0.5)                     # equal genes are kept


def test_sbx_pairs_cross_each_pair_with_the_crossover_rate():
    rng = np.random.default_rng(3)
    Z = np.tile(np.r_[P1, P2].reshape(2, -1), (5000, 1))  # 5000 identical pairs, and an odd last row
    Z = np.vstack([Z, P1])
    out = sbx_pairs(rng, Z, rate=0.7, eta=15.0)
    changed = np.any(out[:-1:2] != Z[:-1:2], axis=1) | np.any(out[1::2] != Z[1::2], axis=1)
    # a pair that mates changes unless none of its crossable genes is drawn (1/2 each, 5 genes)
    assert changed.mean() == pytest.approx(0.7 * (1 - 0.5 ** 5), abs=0.02)
    assert np.array_equal(out[-1], P1)


@pytest.mark.parametrize("eta, rate", [(20.0, 0.5), (5.0, 1.0)])
def test_polynomial_mutation_is_distributed_as_deaps(eta, rate):
    parent = np.array([0.0, 0.3, 0.9, 1.0, 0.5])
    ref = deap_draws(lambda a: tools.mutPolynomialBounded(a, eta=eta, low=0.0, up=1.0, indpb=rate), [parent],
                     DRAWS, 4)
    rng = np.random.default_rng(5)
    ours = polynomial_mutation(rng, np.tile(parent, (DRAWS, 1)), eta, rate)
    for k in range(parent.size):
        same_distribution(ref[:, 0, k], ours[:, k])
    assert np.all((ours >= 0) & (ours <= 1))


def test_binary_tournament_win_rates_follow_deb_ranks_as_deaps():
    n = 6
    key_v = np.array([0.0, 0.0, 0.3, 0.0, 2.0, 0.3])      # three feasible, then by violation
    key_f = np.array([5.0, 1.0, -9.0, 3.0, -50.0, -10.0])
    ranks = deb_ranks(key_v, key_f)
    assert list(np.argsort(ranks)) == [1, 3, 0, 5, 2, 4]
    picks = tournament(np.random.default_rng(6), ranks, 60000, 2)
    ours = np.bincount(picks, minlength=n) / picks.size
    # with replacement: the individual of rank r wins with ((n - r)^2 - (n - r - 1)^2) / n^2
    r = ranks.astype(float)
    exact = ((n - r) ** 2 - (n - r - 1) ** 2) / n ** 2
    assert ours == pytest.approx(exact, abs=0.01)
    from optdesign.drivers.genetic import Individual

    inds = []
    for kv, kf in zip(key_v, key_f):
        ind = Individual([0.0])
        ind.fitness.values = (kv, kf)
        inds.append(ind)
    random.seed(7)
    chosen = tools.selTournament(inds, 60000, tournsize=2)
    theirs = np.array([sum(c is i for c in chosen) for i in inds]) / 60000
    assert ours == pytest.approx(theirs, abs=0.01)


def test_hall_of_fame_keeps_the_best_distinct_individuals():
    hof = HallOfFame(3, 2)
    Z = np.array([[0.1, 0.1], [0.2, 0.2], [0.1, 0.1], [0.3, 0.3], [0.4, 0.4]])
    hof.update(Z, key_v=[0, 0, 0, 0.5, 0], key_f=[2.0, 1.0, 2.0, -5.0, 3.0], vmax=[0, 0, 0, 0.5, 0])
    assert hof.Z.tolist() == [[0.2, 0.2], [0.1, 0.1], [0.4, 0.4]]        # the duplicate is kept once
    hof.update(np.array([[0.5, 0.5], [0.2, 0.2]]), key_v=[0, 0], key_f=[1.5, 1.0], vmax=[0, 0])
    assert hof.Z.tolist() == [[0.2, 0.2], [0.5, 0.5], [0.1, 0.1]] and list(hof.key_f) == [1.0, 1.5, 2.0]
    again = HallOfFame(3, 2).restore(hof.state())
    assert np.array_equal(again.Z, hof.Z) and np.array_equal(again.key_f, hof.key_f)


def test_generator_state_round_trips_through_a_64_bit_store():
    rng = np.random.default_rng(11)
    rng.random(5)
    state = generator_state(rng)
    assert all(not isinstance(v, int) or abs(v) < 2**63 for v in state["state"].values())
    assert np.array_equal(restore_generator(state).random(7), rng.random(7))
