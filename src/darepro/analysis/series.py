"""The points of Fig. 1 (d_T against lambda) and Fig. 5 (d_T against c_p) as data frames.

One row per point: the method, its setting, and the summary of its finished episodes
(:func:`darepro.analysis.stats.summarise`): ``n``, ``found``, ``unfinished``, ``expected``,
``mean``, ``std`` (sample std, metres) and ``note``. The figures, the report and the claim
check all read these.
"""

from __future__ import annotations

import math

import pandas as pd

from darepro.analysis.experiments import (
    NF,
    AnalysisConfig,
    fig1_points,
    fig5_points,
    required,
    select,
)
from darepro.analysis.paper import PaperValues
from darepro.analysis.stats import Summary, summarise
from darepro.experiments import DA


def _summary(s: Summary) -> dict[str, object]:
    return {**s.columns(), "note": s.flag}


def lambda_series(frame: pd.DataFrame, cfg: AnalysisConfig) -> pd.DataFrame:
    """Fig. 1: d_T of IG per gain estimator (``naive``, ``true``) and lambda, in ``fig1.env``.

    Lambda = 0 is the NF episodes, in both series. Columns ``gain``, ``lambda_m``,
    ``label`` and the summary columns.

    Raises
    ------
    ConfigError
        When the config has no ``fig1`` section.

    """
    env = required(cfg.fig1_env, cfg, "fig1")
    rows = [
        {
            "gain": gain,
            "lambda_m": lam,
            "label": m.label,
            **_summary(summarise(select(frame, env, "same", m), cfg.starts)),
        }
        for gain, lam, m in fig1_points(cfg)
    ]
    return pd.DataFrame(rows)


def nf_reference(frame: pd.DataFrame, cfg: AnalysisConfig, env: str) -> Summary:
    """NF's d_T in ``env`` with the true map's predictions (the reference line)."""
    return summarise(select(frame, env, "same", NF), cfg.starts)


def c_p_series(frame: pd.DataFrame, cfg: AnalysisConfig, paper: PaperValues) -> pd.DataFrame:
    """Fig. 5: d_T of DA and IG (naive, ``lambda_default``) per c_p, in ``fig5.env``.

    Columns ``planner``, ``c_p``, ``label``, the summary columns, ``ratio_nf`` (our mean
    over our NF mean), and for DA the paper's value quoted in the LaTeX comments below its
    Fig. 5 (``paper_mean``, office) and its ratio to the paper's NF there
    (``paper_ratio_nf``); NaN where the paper quotes none.

    Raises
    ------
    ConfigError
        When the config has no ``fig5`` section.

    """
    env = required(cfg.fig5_env, cfg, "fig5")
    nf = nf_reference(frame, cfg, env)
    paper_nf = paper.fig5_nf.mean
    rows = []
    for planner, c_p, m in fig5_points(cfg):
        s = summarise(select(frame, env, "same", m), cfg.starts)
        quoted = paper.fig5_da(c_p) if planner == DA else None
        paper_mean = quoted.mean if quoted is not None else math.nan
        rows.append(
            {
                "planner": planner,
                "c_p": c_p,
                "label": m.label,
                **_summary(s),
                "ratio_nf": s.mean / nf.mean if nf.n and s.n else math.nan,
                "paper_mean": paper_mean,
                "paper_ratio_nf": paper_mean / paper_nf,
            }
        )
    return pd.DataFrame(rows)
