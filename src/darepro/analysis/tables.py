"""Tables I and II and the comparisons with nearest frontier, as data frames.

Each function takes an episode table (:mod:`darepro.analysis.episodes`) and the analysis
config, and returns one row per table cell with our number, the paper's, the ratio to NF
(ours and the paper's, so that our maps and the paper's can be compared), and the paired
comparison with NF (:mod:`darepro.analysis.stats`). Unfinished episodes are excluded from
every statistic and counted in ``unfinished``; ``flag`` says so, and says when a cell has
fewer start locations than the config asks for; ``note`` says why a statistic of the
comparison is undefined or weak.
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from darepro.analysis.experiments import (
    NF,
    AnalysisConfig,
    Method,
    fig1_points,
    fig5_points,
    required,
    select,
    table2_conditions,
)
from darepro.analysis.paper import MeanStd, PaperValues
from darepro.analysis.stats import Paired, Summary, compare, paired_differences, summarise

NAN = math.nan


def _finished(rows: pd.DataFrame) -> pd.DataFrame:
    return rows[rows["finished"].astype(bool)]


def paired(
    frame: pd.DataFrame,
    cfg: AnalysisConfig,
    method: Method,
    truth: str,
    prediction: str,
    reference: Method = NF,
    ref_truth: str | None = None,
    ref_prediction: str | None = None,
) -> Paired | None:
    """Compare ``method`` with ``reference`` start by start (finished episodes only).

    The reference runs on ``ref_truth`` / ``ref_prediction`` (default: the same condition).
    Returns None when either side has no episodes at all.
    """
    a = select(frame, truth, prediction, method)
    b = select(frame, ref_truth or truth, ref_prediction or prediction, reference)
    if a.empty or b.empty:
        return None
    diffs = paired_differences(_finished(a), _finished(b))
    return compare(diffs.to_numpy(), cfg.bootstrap_samples, cfg.bootstrap_seed)


def _ratio(a: float, b: float) -> float:
    return a / b if math.isfinite(a) and math.isfinite(b) and b != 0 else NAN


def _paper(v: MeanStd | None) -> tuple[float, float]:
    return (v.mean, v.std) if v is not None else (NAN, NAN)


def _cell(s: Summary) -> dict[str, Any]:
    return s.columns("d_T_mean_m", "d_T_std_m")


def _delta(c: Paired | None) -> dict[str, Any]:
    if c is None:
        c = Paired(0, NAN, NAN, NAN, NAN, NAN, "")
    return {
        "delta_nf_mean_m": c.mean,
        "delta_nf_std_m": c.std,
        "n_paired": c.n,
        "delta_ci_low_m": c.ci_low,
        "delta_ci_high_m": c.ci_high,
        "wilcoxon_p": c.p,
    }


def table1(
    frame: pd.DataFrame,
    cfg: AnalysisConfig,
    paper: PaperValues,
    envs: tuple[str, ...] | None = None,
    methods: list[Method] | None = None,
) -> pd.DataFrame:
    """Table I: d_T per method and environment, and the per-start difference to NF.

    Rows are (env, method) in the config's order of environments and NF, DA, IG; columns
    ``d_T_mean_m``, ``d_T_std_m`` (sample std), ``paper_*``, ``ratio_nf`` (our mean over our
    NF mean), ``paper_ratio_nf``, ``delta_nf_mean_m`` and ``delta_nf_std_m`` (the
    difference to NF per start location, then its mean and sample std, as in the paper),
    ``paper_delta_nf_*``, the bootstrap interval and Wilcoxon p of that difference,
    ``flag`` and ``note``.

    ``envs`` and ``methods`` replace the config's Table I ones (the baselines table).

    Raises
    ------
    ConfigError
        When the config has no ``table1`` section.

    """
    out = []
    for env in envs if envs is not None else required(cfg.table1_envs, cfg, "table1"):
        nf = summarise(select(frame, env, "same", NF), cfg.starts)
        paper_nf, _ = _paper(paper.table1(NF.planner, env))
        for m in methods if methods is not None else cfg.table1_methods():
            s = summarise(select(frame, env, "same", m), cfg.starts)
            pm, ps = _paper(paper.table1(m.planner, env))
            c = None if m == NF else paired(frame, cfg, m, env, "same")
            pdm, pds = _paper(paper.table1_delta(m.planner, env))
            out.append(
                {
                    "env": env,
                    "method": m.planner,
                    "label": m.label,
                    **_cell(s),
                    "paper_d_T_mean_m": pm,
                    "paper_d_T_std_m": ps,
                    "ratio_nf": _ratio(s.mean, nf.mean),
                    "paper_ratio_nf": _ratio(pm, paper_nf),
                    **_delta(c),
                    "paper_delta_nf_mean_m": pdm,
                    "paper_delta_nf_std_m": pds,
                    "flag": s.flag,
                    "note": c.note if c else "",
                }
            )
    return pd.DataFrame(out)


def baselines(frame: pd.DataFrame, cfg: AnalysisConfig, paper: PaperValues) -> pd.DataFrame:
    """Compute the baselines table: every ``baselines.planners`` method in every ``baselines.envs``.

    The columns and statistics are Table I's (paired with NF per start location); the
    paper's numbers appear where it has them (NF, DA, IG at the Table I settings).

    Raises
    ------
    ConfigError
        When the config has no ``baselines`` section.

    """
    envs = required(cfg.baselines_envs, cfg, "baselines")
    return table1(frame, cfg, paper, envs, cfg.baselines_methods())


def table2(frame: pd.DataFrame, cfg: AnalysisConfig, paper: PaperValues) -> pd.DataFrame:
    """Table II: d_T per method and (environment, prediction) with clutter.

    Rows are NF, DA, IG, each in (clean, clean), (cluttered, clean), (cluttered,
    cluttered); ``ratio_nf`` is over NF in the same condition, ``ratio_clean_nf`` over NF in
    the clean environment (so the clutter's cost shows as a ratio too). The paper's values
    are its office numbers, whatever ``table2.env`` is.

    Raises
    ------
    ConfigError
        When the config has no ``table2`` section.

    """
    env = required(cfg.table2_env, cfg, "table2")
    conditions = table2_conditions(env)
    nf = {
        (e, p): summarise(select(frame, truth, tag, NF), cfg.starts)
        for e, p, truth, tag in conditions
    }
    paper_nf = {(e, p): _paper(paper.table2(NF.planner, e, p))[0] for e, p, _, _ in conditions}
    clean = ("clean", "clean")
    out = []
    for m in cfg.table1_methods():
        for e, p, truth, tag in conditions:
            s = summarise(select(frame, truth, tag, m), cfg.starts)
            pm, ps = _paper(paper.table2(m.planner, e, p))
            c = None if m == NF else paired(frame, cfg, m, truth, tag)
            out.append(
                {
                    "env": env,
                    "method": m.planner,
                    "label": m.label,
                    "environment": e,
                    "prediction": p,
                    "truth": truth,
                    "prediction_tag": tag,
                    **_cell(s),
                    "paper_d_T_mean_m": pm,
                    "paper_d_T_std_m": ps,
                    "ratio_nf": _ratio(s.mean, nf[e, p].mean),
                    "paper_ratio_nf": _ratio(pm, paper_nf[e, p]),
                    "ratio_clean_nf": _ratio(s.mean, nf[clean].mean),
                    "paper_ratio_clean_nf": _ratio(pm, paper_nf[clean]),
                    **_delta(c),
                    "flag": s.flag,
                    "note": c.note if c else "",
                }
            )
    return pd.DataFrame(out)


COMPARISON_COLUMNS = (
    "experiment",
    "env",
    "truth",
    "prediction",
    "method",
    "planner",
    "gain",
    "lambda_m",
    "c_p",
    "reference",
    "ref_truth",
    "ref_prediction",
    "n",
    "mean_diff_m",
    "std_diff_m",
    "ci_low_m",
    "ci_high_m",
    "wilcoxon_p",
    "note",
)
"""The columns of :func:`comparisons`."""


def comparisons(frame: pd.DataFrame, cfg: AnalysisConfig) -> pd.DataFrame:
    """Every paired comparison of the run, one row each (see :data:`COMPARISON_COLUMNS`).

    * ``table1``: DA and IG against NF in every environment;
    * ``table2``: DA and IG against NF in every clutter condition, and every method in a
      cluttered condition against itself in the clean environment;
    * ``fig1``: every IG point (both estimators, lambda != 0) against NF;
    * ``fig5``: DA and IG at every c_p against NF.

    ``mean_diff_m`` is method minus reference, per start location, averaged. Comparisons
    where either side has no episodes are left out.
    """
    jobs: list[tuple[str, str, Method, str, str, Method, str, str]] = []
    for env in cfg.table1_envs or ():
        for m in cfg.table1_methods()[1:]:
            jobs.append(("table1", env, m, env, "same", NF, env, "same"))
    if cfg.table2_env is not None:
        env = cfg.table2_env
        conditions = table2_conditions(env)
        for _, _, truth, tag in conditions:
            for m in cfg.table1_methods()[1:]:
                jobs.append(("table2", env, m, truth, tag, NF, truth, tag))
        for m in cfg.table1_methods():
            for _, _, truth, tag in conditions[1:]:
                jobs.append(("table2", env, m, truth, tag, m, env, "same"))
    if cfg.fig1_env is not None:
        for _, lam, m in fig1_points(cfg):
            if lam != 0:
                jobs.append(
                    ("fig1", cfg.fig1_env, m, cfg.fig1_env, "same", NF, cfg.fig1_env, "same")
                )
    if cfg.fig5_env is not None:
        env = cfg.fig5_env
        for _, _, m in fig5_points(cfg):
            jobs.append(("fig5", env, m, env, "same", NF, env, "same"))
    out = []
    for experiment, env, m, truth, tag, ref, ref_truth, ref_tag in jobs:
        c = paired(frame, cfg, m, truth, tag, ref, ref_truth, ref_tag)
        if c is None:
            continue
        out.append(
            {
                "experiment": experiment,
                "env": env,
                "truth": truth,
                "prediction": tag,
                "method": m.label,
                "planner": m.planner,
                "gain": m.gain,
                "lambda_m": m.lambda_m,
                "c_p": m.c_p,
                "reference": ref.label,
                "ref_truth": ref_truth,
                "ref_prediction": ref_tag,
                "n": c.n,
                "mean_diff_m": c.mean,
                "std_diff_m": c.std,
                "ci_low_m": c.ci_low,
                "ci_high_m": c.ci_high,
                "wilcoxon_p": c.p,
                "note": c.note,
            }
        )
    return pd.DataFrame(out, columns=list(COMPARISON_COLUMNS))
