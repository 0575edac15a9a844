"""Statistics of completion distances: mean (sample std), and paired comparisons.

The paper reports d_T as mean (std) over start locations, and the difference to nearest
frontier "computed per starting location": the difference of the two episodes from the
same start, then its mean (std). Here every std is the **sample** standard deviation
(``ddof=1``); it is NaN for fewer than two values.

Beyond the paper, every paired comparison also gets

* a percentile bootstrap 95% confidence interval of the mean difference: the start
  locations are resampled with replacement ``samples`` times, from
  ``numpy.random.default_rng(seed)`` created afresh for each comparison (so a comparison's
  interval does not depend on which others were computed);
* the two-sided p-value of the Wilcoxon signed-rank test (:func:`scipy.stats.wilcoxon`,
  zero differences dropped, ``zero_method="wilcox"``).

Either is NaN, with a note saying why, when it is undefined. An interval from fewer than
:data:`MIN_INTERVAL_STARTS` start locations is printed with a mark and a note
(:func:`darepro.analysis.table_text.interval`): with so few starts the bootstrap has few
distinct resamples (3 from 2 starts, 10 from 3) and its interval is the spread of the
differences, not a 95% interval.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray
from scipy import stats

MIN_INTERVAL_STARTS = 5
"""Fewest paired start locations whose bootstrap interval is printed without a caveat."""


def mean_std(values: ArrayLike) -> tuple[float, float]:
    """Return the mean and the sample std (``ddof=1``) of ``values``.

    >>> mean_std([1.0, 2.0, 3.0])
    (2.0, 1.0)
    >>> mean_std([5.0])
    (5.0, nan)
    >>> mean_std([])
    (nan, nan)
    """
    v = np.asarray(values, dtype=np.float64)
    mean = float(v.mean()) if v.size else math.nan
    std = float(v.std(ddof=1)) if v.size >= 2 else math.nan
    return mean, std


def paired_differences(method: pd.DataFrame, reference: pd.DataFrame) -> pd.Series:
    """Return ``d_T(method) - d_T(reference)`` per start location both have.

    Parameters
    ----------
    method, reference : DataFrame
        Episode rows with columns ``start`` and ``d_T_m``, at most one per start.

    Returns
    -------
    Series of float64, metres
        Indexed by start, increasing; starts missing from either side are left out.

    Examples
    --------
    >>> a = pd.DataFrame({"start": [0, 1, 2], "d_T_m": [10.0, 12.0, 9.0]})
    >>> b = pd.DataFrame({"start": [2, 0], "d_T_m": [10.0, 11.0]})
    >>> paired_differences(a, b).to_dict()
    {0: -1.0, 2: -1.0}

    """
    m = method.set_index("start")["d_T_m"]
    r = reference.set_index("start")["d_T_m"]
    common = m.index.intersection(r.index).sort_values()
    return (m.loc[common] - r.loc[common]).astype(np.float64).rename("diff_m")


def bootstrap_ci(
    diffs: ArrayLike,
    samples: int,
    seed: int,
    level: float = 0.95,
    statistic: Callable[..., NDArray[np.float64]] = np.mean,
) -> tuple[float, float]:
    """Return the percentile bootstrap interval of the mean (or ``statistic``) of ``diffs``.

    Parameters
    ----------
    diffs : array_like of shape (n,), float
        Paired differences, one per start location.
    samples : int
        Number of bootstrap resamples (each draws ``n`` starts with replacement).
    seed : int
        Seed of ``numpy.random.default_rng``.
    level : float
        Coverage of the interval (0.95: the 2.5th and 97.5th percentiles).
    statistic : callable
        ``statistic(resamples, axis=1)`` of the ``(samples, n)`` resamples; the mean by
        default (``np.median``: the interval of the median).

    Returns
    -------
    (low, high) : tuple of float
        NaN, NaN when ``diffs`` is empty.

    Examples
    --------
    >>> bootstrap_ci([3.0, 3.0, 3.0], 100, 0)
    (3.0, 3.0)
    >>> bootstrap_ci([1.0, 2.0, 30.0], 100, 0, statistic=np.median)[1]
    30.0

    """
    d = np.asarray(diffs, dtype=np.float64)
    if d.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = statistic(d[rng.integers(0, d.size, size=(samples, d.size))], axis=1)
    tail = round(50.0 * (1.0 - level), 9)  # 2.5 for level 0.95, exactly
    low, high = np.percentile(means, [tail, 100.0 - tail])
    return float(low), float(high)


def wilcoxon_p(diffs: ArrayLike) -> tuple[float, str]:
    """Return the two-sided Wilcoxon signed-rank p-value of ``diffs`` and a note.

    Zero differences are dropped (``zero_method="wilcox"``). The p-value is NaN when no
    difference is non-zero; the note also says when zeros were dropped, and when there are
    too few differences for p to fall below 0.05 (fewer than 6: the smallest two-sided p
    of ``k`` non-zero differences is ``2 / 2**k``).

    Examples
    --------
    >>> wilcoxon_p([0.0, 0.0])
    (nan, 'all differences are zero: test undefined')
    >>> p, note = wilcoxon_p([1.0, 2.0, 3.0])
    >>> p, note
    (0.25, '3 non-zero differences: p >= 0.25')

    """
    d = np.asarray(diffs, dtype=np.float64)
    if d.size == 0:
        return math.nan, "no paired starts: test undefined"
    nonzero = int(np.count_nonzero(d))
    if nonzero == 0:
        return math.nan, "all differences are zero: test undefined"
    p = float(stats.wilcoxon(d, zero_method="wilcox").pvalue)
    notes = []
    if nonzero < d.size:
        notes.append(f"{d.size - nonzero} zero differences dropped")
    if nonzero < 6:
        notes.append(f"{nonzero} non-zero differences: p >= {2.0 / 2**nonzero:.3g}")
    return p, "; ".join(notes)


@dataclass(frozen=True)
class Paired:
    """A paired comparison of a method with a reference, over common start locations.

    Attributes
    ----------
    n : int
        Start locations both have.
    mean, std : float
        Mean and sample std of the differences, metres.
    ci_low, ci_high : float
        Bootstrap 95% interval of the mean difference, metres.
    p : float
        Wilcoxon signed-rank two-sided p-value.
    note : str
        Why a value is undefined or weak; ``""`` when nothing to say.

    """

    n: int
    mean: float
    std: float
    ci_low: float
    ci_high: float
    p: float
    note: str


def compare(diffs: ArrayLike, samples: int, seed: int) -> Paired:
    """Summarise paired differences: mean (sample std), bootstrap CI, Wilcoxon p.

    >>> c = compare([-2.0, -1.0, -3.0, -2.0], samples=2000, seed=0)
    >>> c.n, c.mean, c.ci_low <= c.mean <= c.ci_high
    (4, -2.0, True)
    """
    d = np.asarray(diffs, dtype=np.float64)
    mean, std = mean_std(d)
    low, high = bootstrap_ci(d, samples, seed)
    p, note = wilcoxon_p(d)
    if d.size == 1:
        note = "; ".join(n for n in ("1 paired start: no std, the interval is a point", note) if n)
    return Paired(int(d.size), mean, std, low, high, p, note)


def finished_values(rows: pd.DataFrame) -> NDArray[np.float64]:
    """Return the ``d_T_m`` of the finished episodes among ``rows``, metres."""
    return rows.loc[rows["finished"].astype(bool), "d_T_m"].to_numpy(dtype=np.float64)


@dataclass(frozen=True)
class Summary:
    """d_T of one method in one condition, over its finished episodes.

    Attributes
    ----------
    n : int
        Finished episodes, the ones the mean and std are over.
    found : int
        Episodes found, finished or not.
    unfinished : int
        Episodes that did not finish (excluded from the statistics).
    expected : int
        Start locations the config asks for.
    mean, std : float
        Mean and sample std of d_T, metres (NaN when undefined).

    """

    n: int
    found: int
    unfinished: int
    expected: int
    mean: float
    std: float

    def columns(self, mean: str = "mean", std: str = "std") -> dict[str, int | float]:
        """Return the counts, then mean and std under the given column names (a table row).

        >>> Summary(8, 9, 1, 10, 1.0, 0.1).columns("d_T_mean_m", "d_T_std_m")
        {'n': 8, 'found': 9, 'unfinished': 1, 'expected': 10, 'd_T_mean_m': 1.0, 'd_T_std_m': 0.1}
        """
        return {
            "n": self.n,
            "found": self.found,
            "unfinished": self.unfinished,
            "expected": self.expected,
            mean: self.mean,
            std: self.std,
        }

    @property
    def flag(self) -> str:
        """What a reader must know about this cell; ``""`` when it is complete.

        >>> Summary(8, 9, 1, 10, 1.0, 0.1).flag
        '1 unfinished excluded; 9 of 10 starts found'
        """
        parts = []
        if self.unfinished:
            parts.append(f"{self.unfinished} unfinished excluded")
        if self.found != self.expected:
            parts.append(f"{self.found} of {self.expected} starts found")
        return "; ".join(parts)


def summarise(rows: pd.DataFrame, expected: int) -> Summary:
    """Summarise the episodes of one method in one condition (see :class:`Summary`)."""
    values = finished_values(rows)
    mean, std = mean_std(values)
    found = len(rows)
    return Summary(values.size, found, found - values.size, expected, mean, std)
