import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from darepro.analysis.stats import (
    Summary,
    bootstrap_ci,
    compare,
    mean_std,
    paired_differences,
    summarise,
    wilcoxon_p,
)


def _rows(values, starts=None, finished=None):
    n = len(values)
    return pd.DataFrame(
        {
            "start": list(starts if starts is not None else range(n)),
            "d_T_m": values,
            "finished": finished if finished is not None else [True] * n,
        }
    )


def test_delta_to_nf_is_per_start_then_mean_and_sample_std():
    # starts given in different orders; start 3 only in the method, start 4 only in NF
    da = _rows([90.0, 100.0, 80.0, 70.0], starts=[2, 0, 1, 3])
    nf = _rows([110.0, 100.0, 95.0, 60.0], starts=[0, 1, 2, 4])
    d = paired_differences(da, nf)
    assert d.index.tolist() == [0, 1, 2]
    assert d.tolist() == [100.0 - 110.0, 80.0 - 100.0, 90.0 - 95.0]  # -10, -20, -5
    mean, std = mean_std(d)
    assert mean == pytest.approx(-35.0 / 3)
    assert std == pytest.approx(
        math.sqrt(((-10 + 35 / 3) ** 2 + (-20 + 35 / 3) ** 2 + (-5 + 35 / 3) ** 2) / 2)
    )
    assert std == pytest.approx(float(np.std(d, ddof=1)))


def test_delta_mean_differs_from_difference_of_means_when_starts_differ():
    da = _rows([100.0, 200.0], starts=[0, 1])
    nf = _rows([110.0, 500.0], starts=[0, 2])
    assert paired_differences(da, nf).tolist() == [-10.0]


def test_bootstrap_is_deterministic_for_a_seed_and_contains_the_mean():
    d = np.array([-30.0, -12.0, -25.0, 4.0, -18.0, -40.0, -9.0, -22.0, -15.0, -28.0])
    a = bootstrap_ci(d, 2000, seed=7)
    assert a == bootstrap_ci(d, 2000, seed=7)
    assert a != bootstrap_ci(d, 2000, seed=8)
    assert a[0] < d.mean() < a[1]
    assert d.min() <= a[0] and a[1] <= d.max()


def test_bootstrap_by_hand_with_the_same_generator():
    d = np.array([1.0, 5.0, 2.0])
    rng = np.random.default_rng(3)
    means = d[rng.integers(0, 3, size=(100, 3))].mean(axis=1)
    assert bootstrap_ci(d, 100, 3) == tuple(np.percentile(means, [2.5, 97.5]))


def test_bootstrap_of_nothing_is_nan():
    assert all(math.isnan(v) for v in bootstrap_ci([], 10, 0))


@pytest.mark.parametrize(
    "d",
    [
        [1.0, -2.0, 3.0, 4.0, 5.0, 6.5, -0.5, 8.0, 9.0, 10.0],
        [1.0, 1.0, 1.0, -1.0, 2.0, 2.0, 3.0],  # ties
        [0.0, 3.0, -1.0, 2.0, 5.0, 4.0, 6.0],  # a zero
    ],
)
def test_wilcoxon_matches_scipy(d):
    p, _ = wilcoxon_p(d)
    assert p == sps.wilcoxon(d, zero_method="wilcox").pvalue


def test_wilcoxon_edge_cases_give_nan_or_a_note_not_a_crash():
    assert wilcoxon_p([]) == (
        pytest.approx(math.nan, nan_ok=True),
        "no paired starts: test undefined",
    )
    p, note = wilcoxon_p([0.0, 0.0, 0.0])
    assert math.isnan(p) and "all differences are zero" in note
    p, note = wilcoxon_p([0.0, 2.0])
    assert p == 1.0 and "1 zero differences dropped" in note and "p >= 1" in note
    p, note = wilcoxon_p([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    assert p == pytest.approx(2 / 64) and note == ""


def test_compare_of_a_single_start_has_no_std_and_says_so():
    c = compare([-4.0], samples=50, seed=0)
    assert c.n == 1 and c.mean == -4.0 and math.isnan(c.std)
    assert (c.ci_low, c.ci_high) == (-4.0, -4.0)
    assert "1 paired start" in c.note


def test_summary_excludes_unfinished_episodes_and_flags_them():
    rows = _rows([10.0, 20.0, 99.0], finished=[True, True, False])
    s = summarise(rows, expected=4)
    assert s == Summary(
        n=2, found=3, unfinished=1, expected=4, mean=15.0, std=pytest.approx(math.sqrt(50))
    )
    assert s.flag == "1 unfinished excluded; 3 of 4 starts found"
    assert summarise(_rows([1.0, 2.0]), expected=2).flag == ""
