"""The Latin hypercube sampler: scipy's points, bit for bit, without importing scipy.stats."""
import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import qmc

from optdesign.sampling import unit_sample


@pytest.mark.parametrize("n, d, seed", [(1, 1, 0), (7, 4, 1), (200, 6, 5), (2000, 4, 0), (33, 2, 2**40)])
def test_latin_hypercube_is_scipys(n, d, seed):
    ours = unit_sample(n, d, "lhs", seed)
    assert np.array_equal(ours, qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n))
    cells = np.floor(ours * n).astype(int)
    assert all(sorted(col) == list(range(n)) for col in cells.T)    # one point per slice of each axis


def test_sampling_does_not_import_scipy_stats():
    code = ("import sys; from optdesign.sampling import unit_sample; unit_sample(50, 3, 'lhs', 0); "
            "print('scipy.stats' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
