"""The map study's tables: per episode, per map, per family, and against connectivity.

Reads the files the study's jobs wrote (:mod:`darepro.study` names them) and nothing else:

* **episodes** (:func:`episodes_table`): one row per episode, columns ``family``, ``map``,
  ``protocol``, ``planner``, ``start``, then d_T and how the episode ended;
* **maps** (:func:`maps_table`): one row per (family, map, protocol, planner): the mean
  d_T over the map's starts and its ratio to the baseline (NF) of the same protocol on the
  same map. A map enters a comparison only when every start of both planners finished
  (an unfinished episode's d_T is not a completion distance); otherwise its ratio is empty
  and the row says why;
* **map info** (:func:`map_info_table`): one row per map, the figures of ``darepro
  map-info`` and the connectivity measures of :data:`MEASURES`;
* **ratios** (:func:`ratios_table`): per family (and pooled) and protocol, for every
  planner but the baseline, the distribution of its per-map ratio to NF over the maps:
  median with a bootstrap 95% interval, the share of maps where it is shorter than NF
  with its exact (Clopper-Pearson) 95% interval, and the paired comparison over maps of
  :func:`darepro.analysis.stats.compare` (mean per-map difference in metres, bootstrap
  interval, Wilcoxon signed-rank p);
* **connectivity** (:func:`connectivity_table`): per family (and pooled), protocol and
  planner, Spearman's rank correlation between the planner's relative gain over NF
  (``1 - ratio``: the share of NF's path it saves) and each measure, with a percentile
  bootstrap 95% interval (maps resampled with replacement) and its p-value.

Every bootstrap draws from ``numpy.random.default_rng(seed)`` created afresh for each
statistic, as :mod:`darepro.analysis.stats` does, so one statistic's interval does not
depend on which others were computed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray
from scipy import stats as sps

from darepro.analysis import episodes
from darepro.analysis.episodes import ResultFileError, episode_row
from darepro.analysis.stats import bootstrap_ci, compare
from darepro.results import read_result
from darepro.study import Study, episode_dir, info_path

POOLED = "(pooled)"
"""The ``family`` of a row over the maps of every family together."""


@dataclass(frozen=True)
class Measure:
    """A connectivity measure of a map: its column, what it is, its unit."""

    column: str
    title: str
    unit: str


MEASURES = (
    Measure("loops_per_100m2", "loops (cycles) per 100 m² of interior", "1/100 m²"),
    Measure("dead_ends_per_100m2", "dead ends per 100 m² of interior", "1/100 m²"),
    Measure("loops", "loops (independent cycles of the free space)", "count"),
    Measure("dead_ends", "dead ends of the interior's skeleton", "count"),
    Measure("interior_area_m2", "interior area", "m²"),
    Measure("segments", "wall segments", "count"),
)
"""The measures the gain is correlated with, from ``darepro map-info``
(:mod:`darepro.world.mapinfo`); the first is the paper's "connectivity" read as loops."""

STUDY_KEYS = ("family", "map", "protocol")
"""The columns that place an episode in the study, before the planner and the start."""
EPISODE_COLUMNS = (
    *STUDY_KEYS,
    "planner",
    "start",
    *(c for c in episodes.EPISODE_COLUMNS if c in ("d_T_m", "steps", "plans", "termination")),
    *(c for c in episodes.EPISODE_COLUMNS if c in ("finished", "known_interior_fraction")),
    "fallbacks",
)
"""The columns of the study's episode table: where, who, then how the episode ended (the
columns of :data:`darepro.analysis.episodes.EPISODE_COLUMNS` of those names)."""


# --------------------------------------------------------------------------------------
# Reading


def episodes_table(study_dir: str | Path, study: Study) -> pd.DataFrame:
    """Read every episode of the study (:data:`EPISODE_COLUMNS`), in the study's job order.

    Raises
    ------
    ResultFileError
        When a result is missing or its tags disagree with where it lies.

    """
    rows = []
    for j in study.episode_jobs():
        for m in j.maps:
            for k in range(study.starts):
                d = Path(study_dir) / episode_dir(j.family, j.protocol_name, j.planner, m.name, k)
                path = d / "result.json"
                if not path.is_file():
                    raise ResultFileError(f"{path}: missing; expected the study's episode")
                doc = read_result(path)
                row = episode_row(doc, str(path))
                tags = doc.get("tags") or {}
                want = {"family": j.family, "map": m.name, "protocol": j.protocol_name}
                for key, value in want.items():
                    if tags.get(key) != value:
                        raise ResultFileError(
                            f"{path}: tag {key}={tags.get(key)!r}; expected {value!r} "
                            "(the file lies where the study puts that episode)"
                        )
                if row["planner"] != j.planner or row["start"] != k:
                    raise ResultFileError(
                        f"{path}: planner {row['planner']}, start {row['start']}; expected "
                        f"{j.planner}, start {k}"
                    )
                rows.append({**want, **row})
    frame = pd.DataFrame(rows)
    return frame.loc[:, list(EPISODE_COLUMNS)].reset_index(drop=True)


def map_info_table(study_dir: str | Path, study: Study) -> pd.DataFrame:
    """One row per map: family, map, seed or source, and the :data:`MEASURES`."""
    rows = []
    for f in study.families:
        for m in f.maps:
            path = Path(study_dir) / info_path(f.name, m.name)
            try:
                info = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise ResultFileError(f"{path}: cannot read the map's info ({exc})") from exc
            area = float(info["interior_area_m2"])
            rows.append(
                {
                    "family": f.name,
                    "map": m.name,
                    "seed": m.seed if m.seed is not None else math.nan,
                    "source": m.path or "",
                    "interior_area_m2": area,
                    "loops": int(info["loops"]),
                    "dead_ends": int(info["dead_ends"]),
                    "loops_per_100m2": 100.0 * int(info["loops"]) / area,
                    "dead_ends_per_100m2": 100.0 * int(info["dead_ends"]) / area,
                    "segments": int(info["n_segments"]),
                    "interior_components": int(info["interior_components"]),
                    "bbox_w_m": float(info["bbox_m"][0]),
                    "bbox_h_m": float(info["bbox_m"][1]),
                }
            )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------
# Per map


def maps_table(episodes: pd.DataFrame, study: Study) -> pd.DataFrame:
    """One row per (family, map, protocol, planner): mean d_T and the ratio to the baseline.

    Columns ``family``, ``map``, ``protocol``, ``planner``, ``starts``, ``finished``,
    ``d_T_mean_m``, ``d_T_std_m``, ``ratio_to_baseline`` (NaN for the baseline itself and
    where the map is not compared), ``gain_vs_baseline`` (``1 - ratio``) and ``note``.
    """
    rows = []
    groups = episodes.groupby(["family", "map", "protocol", "planner"], sort=False)
    means = {}
    complete = {}
    for key, g in groups:
        done = g[g["finished"].astype(bool)]
        means[key] = float(g["d_T_m"].mean())
        complete[key] = len(done) == study.starts == len(g)
    for (family, name, protocol, planner), g in groups:
        key = (family, name, protocol, planner)
        base = (family, name, protocol, study.baseline)
        d = g["d_T_m"].to_numpy(dtype=np.float64)
        ratio, note = math.nan, ""
        if not complete[key]:
            note = f"{int((~g['finished'].astype(bool)).sum())} of {len(g)} episodes unfinished"
        if planner != study.baseline:
            if base not in means:
                note = f"no {study.baseline} episodes on this map"
            elif not complete[base]:
                note = note or f"{study.baseline}'s episodes unfinished"
            elif complete[key]:
                ratio = means[key] / means[base]
        rows.append(
            {
                "family": family,
                "map": name,
                "protocol": protocol,
                "planner": planner,
                "starts": len(g),
                "finished": int(g["finished"].astype(bool).sum()),
                "d_T_mean_m": float(d.mean()),
                "d_T_std_m": float(d.std(ddof=1)) if d.size > 1 else math.nan,
                "ratio_to_baseline": ratio,
                "gain_vs_baseline": 1.0 - ratio,
                "note": note,
            }
        )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------
# Statistics over maps


def share_interval(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a share of ``k`` in ``n``.

    >>> share_interval(10, 10)[1], round(share_interval(10, 10)[0], 4)
    (1.0, 0.6915)
    >>> share_interval(0, 0)
    (nan, nan)
    """
    if n == 0:
        return math.nan, math.nan
    ci = sps.binomtest(k, n).proportion_ci(confidence_level=level, method="exact")
    return float(ci.low), float(ci.high)


def median_interval(
    values: ArrayLike, samples: int, seed: int, level: float = 0.95
) -> tuple[float, float]:
    """Return the percentile bootstrap interval of the median of ``values`` (NaN when empty).

    >>> median_interval([2.0, 2.0, 2.0], 100, 0)
    (2.0, 2.0)
    """
    return bootstrap_ci(values, samples, seed, level, statistic=np.median)


def spearman(x: ArrayLike, y: ArrayLike) -> tuple[float, float]:
    """Spearman's rank correlation of ``x`` and ``y`` and its two-sided p-value.

    NaN, NaN when fewer than three pairs or either side is constant.

    >>> round(spearman([1, 2, 3, 4], [1, 3, 2, 4])[0], 9)
    0.8
    >>> spearman([1, 1, 1], [1, 2, 3])
    (nan, nan)
    """
    a, b = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return math.nan, math.nan
    r = sps.spearmanr(a, b)
    return float(r.statistic), float(r.pvalue)


def spearman_interval(
    x: ArrayLike, y: ArrayLike, samples: int, seed: int, level: float = 0.95
) -> tuple[float, float]:
    """Percentile bootstrap interval of Spearman's rho, pairs resampled with replacement.

    A resample in which either side is constant has no rho and is left out; NaN, NaN when
    rho itself is undefined.
    """
    a, b = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if math.isnan(spearman(a, b)[0]):
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, a.size, size=(samples, a.size))
    ra = sps.rankdata(a[idx], axis=1)
    rb = sps.rankdata(b[idx], axis=1)
    ra -= ra.mean(axis=1, keepdims=True)
    rb -= rb.mean(axis=1, keepdims=True)
    den = np.sqrt((ra * ra).sum(axis=1) * (rb * rb).sum(axis=1))
    ok = den > 0
    rho = (ra * rb).sum(axis=1)[ok] / den[ok]
    tail = round(50.0 * (1.0 - level), 9)
    low, high = np.percentile(rho, [tail, 100.0 - tail])
    return float(low), float(high)


def _compared(maps: pd.DataFrame, study: Study, planner: str) -> pd.DataFrame:
    """Return the maps of ``planner``, joined with the baseline's mean d_T on each."""
    own = maps[maps["planner"] == planner]
    base = maps[maps["planner"] == study.baseline][
        ["family", "map", "protocol", "d_T_mean_m"]
    ].rename(columns={"d_T_mean_m": "baseline_d_T_mean_m"})
    out = own.merge(base, on=["family", "map", "protocol"], how="left")
    return out


def _groups(study: Study) -> list[str]:
    """Families, then :data:`POOLED` when there are several."""
    names = [f.name for f in study.families]
    return names + ([POOLED] if len(names) > 1 else [])


def _comparisons(maps: pd.DataFrame, study: Study) -> Iterator[tuple[str, str, str, pd.DataFrame]]:
    """Yield ``(protocol, planner, family, maps)`` for each comparison with the baseline.

    ``maps`` holds the rows of ``planner`` compared with the baseline (a finite ratio), with
    the baseline's mean d_T beside each; families in config order, then :data:`POOLED`.
    """
    for protocol in study.protocols:
        for planner in study.planners(protocol):
            if planner == study.baseline:
                continue
            sel = _compared(maps[maps["protocol"] == protocol], study, planner)
            for family in _groups(study):
                yield (
                    protocol,
                    planner,
                    family,
                    sel if family == POOLED else sel[sel["family"] == family],
                )


def ratios_table(maps: pd.DataFrame, study: Study, samples: int, seed: int) -> pd.DataFrame:
    """Per family (and pooled), protocol and planner: the ratio to the baseline over maps."""
    rows = []
    for protocol, planner, family, g in _comparisons(maps, study):
        ok = g[np.isfinite(g["ratio_to_baseline"].to_numpy(dtype=np.float64))]
        r = ok["ratio_to_baseline"].to_numpy(dtype=np.float64)
        diffs = (ok["d_T_mean_m"] - ok["baseline_d_T_mean_m"]).to_numpy(np.float64)
        c = compare(diffs, samples, seed)
        k = int((r < 1.0).sum())
        lo, hi = share_interval(k, r.size)
        mlo, mhi = median_interval(r, samples, seed)
        rows.append(
            {
                "family": family,
                "protocol": protocol,
                "planner": planner,
                "baseline": study.baseline,
                "maps": int(r.size),
                "excluded": int(len(g) - r.size),
                "shorter": k,
                "longer": int((r > 1.0).sum()),
                "share_shorter": k / r.size if r.size else math.nan,
                "share_ci_low": lo,
                "share_ci_high": hi,
                "median_ratio": float(np.median(r)) if r.size else math.nan,
                "median_ci_low": mlo,
                "median_ci_high": mhi,
                "min_ratio": float(r.min()) if r.size else math.nan,
                "max_ratio": float(r.max()) if r.size else math.nan,
                "mean_delta_m": c.mean,
                "delta_ci_low_m": c.ci_low,
                "delta_ci_high_m": c.ci_high,
                "wilcoxon_p": c.p,
                "note": c.note,
            }
        )
    return pd.DataFrame(rows)


def connectivity_table(
    maps: pd.DataFrame, info: pd.DataFrame, study: Study, samples: int, seed: int
) -> pd.DataFrame:
    """Per family (and pooled), protocol, planner and measure: Spearman rho of gain and measure."""
    rows = []
    for protocol, planner, family, sel in _comparisons(maps, study):
        g = sel[np.isfinite(sel["ratio_to_baseline"].to_numpy(dtype=np.float64))]
        g = g.merge(info, on=["family", "map"], how="left")
        gain = g["gain_vs_baseline"].to_numpy(dtype=np.float64)
        for m in MEASURES:
            x = g[m.column].to_numpy(dtype=np.float64)
            rho, p = spearman(x, gain)
            lo, hi = spearman_interval(x, gain, samples, seed)
            note = ""
            if len(g) < 3:
                many = "maps" if len(g) != 1 else "map"
                note = f"{len(g)} {many}: too few for a rank correlation"
            elif math.isnan(rho):
                note = (
                    f"{m.column} is the same on every map"
                    if np.ptp(x) == 0
                    else "the gain is the same on every map"
                )
            rows.append(
                {
                    "family": family,
                    "protocol": protocol,
                    "planner": planner,
                    "measure": m.column,
                    "maps": len(g),
                    "measure_min": float(x.min()) if x.size else math.nan,
                    "measure_max": float(x.max()) if x.size else math.nan,
                    "rho": rho,
                    "rho_ci_low": lo,
                    "rho_ci_high": hi,
                    "p": p,
                    "note": note,
                }
            )
    return pd.DataFrame(rows)


def two_decimals(x: float) -> str:
    """Return ``x`` with two decimals, without a minus sign on zero (a rank correlation).

    >>> two_decimals(-0.001), two_decimals(0.456)
    ('0.00', '0.46')
    """
    text = f"{x:.2f}"
    return "0.00" if text == "-0.00" else text


def read_table(path: str | Path) -> pd.DataFrame:
    """Read a table written by :func:`~darepro.analysis.table_text.frame_csv`.

    Empty text cells read as ``""``.
    """
    frame = pd.read_csv(path, keep_default_na=False, na_values=[""])
    for column in ("note", "source"):
        if column in frame:
            text = frame[column].astype(object)
            frame[column] = text.where(text.notna(), "")
    return frame


def finite(values: Sequence[Any]) -> NDArray[np.float64]:
    """Return the finite values of ``values`` as float64."""
    v = np.asarray(values, dtype=np.float64)
    return v[np.isfinite(v)]


def read_study_config(path: str | Path) -> tuple[Study, int, int]:
    """Read a study's ``config.yaml`` (``study`` and ``stats`` sections, as the workflow writes it).

    Returns the design (folder families listed from the working directory; protocol
    files not checked: the analysis only reads results), the bootstrap samples and seed.

    Raises
    ------
    ConfigError
        When a section or key is missing.

    """
    from darepro.config import load_yaml
    from darepro.errors import ConfigError
    from darepro.study import study_design

    doc = load_yaml(path)
    try:
        section, stats = doc["study"], doc["stats"]
        samples, seed = int(stats["bootstrap_samples"]), int(stats["bootstrap_seed"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(
            f"{path}: expected the sections study and stats (bootstrap_samples, "
            f"bootstrap_seed) of a study config; missing {exc}"
        ) from None
    return study_design(section), samples, seed
