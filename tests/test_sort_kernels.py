"""The compiled stable sorts against numpy's (issue 33: kernels that compile fast give the same answers)."""

import numpy as np
import pytest

from drake_gov.geometry.sort_kernels import median, sorted_values, stable_argsort


@pytest.mark.parametrize("n", [0, 1, 2, 15, 16, 17, 33, 100, 1000, 4097])
def test_the_stable_argsort_is_numpys_mergesort(n):
    """Floats with many ties and integers: the same permutation as np.argsort(kind="mergesort")
    (a stable sort's permutation is unique), the same sorted values and the same median."""
    rng = np.random.default_rng(n)
    for keys in (rng.integers(0, max(n // 4, 1), n).astype(float), rng.normal(size=n), rng.integers(-5, 5, n),
                 np.sort(rng.normal(size=n))[::-1].copy()):
        np.testing.assert_array_equal(stable_argsort(keys), np.argsort(keys, kind="mergesort"))
        np.testing.assert_array_equal(sorted_values(keys), np.sort(keys))
        if n:
            assert median(keys.astype(float)) == np.median(keys)
