"""Tables I and II and the comparisons as CSV, Markdown and LaTeX (booktabs) text.

The renderers take the frames of :mod:`darepro.analysis.tables`; nothing is computed here
but formatting. Distances have one decimal, ratios three, p-values three significant
digits; a value that is undefined or absent is an em dash. A cell with a note (unfinished
episodes excluded, starts missing) is marked with a dagger and the note is listed under the
table.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

import pandas as pd

from darepro.analysis.experiments import NF, AnalysisConfig
from darepro.analysis.stats import MIN_INTERVAL_STARTS
from darepro.sim.planners import get_planner

DASH = "—"


def paper_name(planner: str) -> str:
    """Return the method's name as a paper's table writes it (its spec's ``title``)."""
    return get_planner(planner).title


def _labels(t: pd.DataFrame) -> list[str]:
    """Return the table's methods (``label``), in row order, each once."""
    return list(dict.fromkeys(t["label"])) if len(t) else []


def num(x: Any, digits: int = 1) -> str:
    """Format a number with ``digits`` decimals, or an em dash when it is NaN.

    >>> num(1892.46), num(float("nan")), num(0.8421, 3)
    ('1892.5', '—', '0.842')
    """
    return DASH if x is None or not math.isfinite(float(x)) else f"{float(x):.{digits}f}"


def c_p_label(c_p: float) -> str:
    """Tick label of a prediction range: ``∞`` for unlimited.

    >>> c_p_label(5.0), c_p_label(math.inf)
    ('5', '∞')
    """
    return "∞" if math.isinf(c_p) else f"{c_p:g}"


def mean_std(mean: Any, std: Any) -> str:
    """``mean (std)`` with one decimal; ``mean`` alone when std is undefined.

    >>> mean_std(1892.5, 50.5), mean_std(12.0, float("nan"))
    ('1892.5 (50.5)', '12.0')
    """
    if not math.isfinite(float(mean)):
        return DASH
    return num(mean) if not math.isfinite(float(std)) else f"{num(mean)} ({num(std)})"


def p_value(p: Any) -> str:
    """Format a p-value with three significant digits, or an em dash.

    >>> p_value(0.001953125), p_value(float("nan"))
    ('0.00195', '—')
    """
    return DASH if not math.isfinite(float(p)) else f"{float(p):.3g}"


FEW_STARTS = "‡"
"""Mark of an interval from fewer than :data:`~darepro.analysis.stats.MIN_INTERVAL_STARTS`
start locations (:func:`few_starts_note` says what it means)."""


def interval(low: Any, high: Any, n: Any = None) -> str:
    """``[low, high]`` with one decimal, or an em dash; marked ``‡`` from fewer than 5 starts.

    ``n`` is the number of paired start locations the interval is from.

    >>> interval(-3.04, 1.0), interval(-3.04, 1.0, n=3), interval(float("nan"), 1.0, n=3)
    ('[-3.0, 1.0]', '[-3.0, 1.0] ‡', '—')
    """
    if not math.isfinite(float(low)):
        return DASH
    text = f"[{num(low)}, {num(high)}]"
    return f"{text} {FEW_STARTS}" if _few(n) else text


def _few(n: Any) -> bool:
    return n is not None and math.isfinite(float(n)) and 0 < int(n) < MIN_INTERVAL_STARTS


def few_starts_note(pairs: Sequence[tuple[Any, Any]]) -> str | None:
    """Return the footnote of :data:`FEW_STARTS`, or None when no interval in ``pairs`` needs it.

    ``pairs`` holds ``(n, low)`` for every interval printed.

    >>> few_starts_note([(10, -3.0), (2, -1.0), (3, float("nan"))])  # doctest: +ELLIPSIS
    '‡ interval from fewer than 5 start locations (n = 2): ... not a 95% interval.'
    """
    small = sorted({int(n) for n, low in pairs if _few(n) and math.isfinite(float(low))})
    if not small:
        return None
    return (
        f"{FEW_STARTS} interval from fewer than {MIN_INTERVAL_STARTS} start locations (n = "
        f"{', '.join(map(str, small))}): the bootstrap has few distinct resamples of so few "
        "starts, so the interval is the spread of their differences, not a 95% interval."
    )


def markdown(headers: Sequence[str], rows: Sequence[Sequence[str]], text: int = 1) -> str:
    """Return a Markdown pipe table: the first ``text`` columns left-aligned, others right.

    >>> print(markdown(["a", "b"], [["x", "1"]]))
    | a | b |
    |---|---:|
    | x | 1 |
    """
    align = ["---"] * text + ["---:"] * (len(headers) - text)
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def tex(text: str) -> str:
    r"""Escape text for LaTeX, writing lambda, c_p and infinity as math.

    >>> tex("IG (naive, λ=4, c_p=inf)")
    'IG (naive, $\\lambda$=4, $c_p$=$\\infty$)'
    """
    out = text.replace("&", r"\&").replace("%", r"\%").replace("#", r"\#").replace("_", r"\_")
    out = out.replace(r"c\_p", "$c_p$").replace("λ", r"$\lambda$").replace("Δ", r"$\Delta$")
    out = out.replace(">=", r"$\geq$")
    return re.sub(r"\binf\b", r"$\\infty$", out).replace("—", "---")


def _notes(frame: pd.DataFrame, key: Sequence[str]) -> list[str]:
    return [
        f"{', '.join(str(r[k]) for k in key)}: {r['flag']}"
        for _, r in frame.iterrows()
        if r["flag"]
    ]


def _dagger(text: str, flag: str, mark: str) -> str:
    return f"{text} {mark}" if flag else text


def _stats_caption(cfg: AnalysisConfig) -> str:
    return (
        "d_T: mean (sample std, ddof=1) over start locations, finished episodes only. "
        "Δ NF: d_T minus NF's from the same start, then mean (sample std). "
        f"CI: 95% percentile bootstrap of the mean Δ ({cfg.bootstrap_samples} resamples "
        f"of the start locations, seed {cfg.bootstrap_seed}). p: two-sided Wilcoxon "
        "signed-rank test of the Δ (zeros dropped). Ratio: mean d_T over NF's mean d_T."
    )


def table1_markdown(t: pd.DataFrame, cfg: AnalysisConfig) -> str:
    """Table I as Markdown: one row per (method, environment), ours beside the paper's."""
    headers = [
        "Method",
        "Env.",
        "d_T ours (m)",
        "d_T paper (m)",
        "ratio NF ours",
        "ratio NF paper",
        "Δ NF ours (m)",
        "Δ NF paper (m)",
        "95% CI of Δ (m)",
        "Wilcoxon p",
        "n",
    ]
    rows = []
    for label in _labels(t):
        for _, r in t[t["label"] == label].iterrows():
            rows.append(
                [
                    str(r["label"]),
                    str(r["env"]),
                    _dagger(mean_std(r["d_T_mean_m"], r["d_T_std_m"]), r["flag"], "†"),
                    mean_std(r["paper_d_T_mean_m"], r["paper_d_T_std_m"]),
                    num(r["ratio_nf"], 3),
                    num(r["paper_ratio_nf"], 3),
                    mean_std(r["delta_nf_mean_m"], r["delta_nf_std_m"]),
                    mean_std(r["paper_delta_nf_mean_m"], r["paper_delta_nf_std_m"]),
                    interval(r["delta_ci_low_m"], r["delta_ci_high_m"], r["n_paired"]),
                    p_value(r["wilcoxon_p"]),
                    f"{r['n']}/{r['expected']}",
                ]
            )
    parts = [
        "**Table I.** Distance at completion d_T per method and environment, predictions "
        "c_p = inf, IG with naive gain at λ = "
        f"{cfg.lambda_default:g}. {_stats_caption(cfg)} n: finished episodes / starts.",
        "",
        markdown(headers, rows, text=2),
    ]
    notes = _notes(t, ["label", "env"])
    if notes:
        parts += ["", "† " + "; ".join(notes)]
    parts += _few_starts(t, "n_paired", "delta_ci_low_m")
    return "\n".join(parts) + "\n"


def _few_starts(t: pd.DataFrame, n: str, low: str) -> list[str]:
    """Return the few-starts footnote lines under a table, if any of its intervals needs one."""
    note = few_starts_note(list(zip(t[n], t[low], strict=True))) if len(t) else None
    return ["", note] if note else []


def table1_latex(t: pd.DataFrame, cfg: AnalysisConfig) -> str:
    """Table I in the paper's layout (booktabs), ours beside the paper's per environment."""
    envs = list(dict.fromkeys(t["env"]))
    k = len(envs)
    head = " & ".join(rf"\multicolumn{{2}}{{c}}{{{tex(e.capitalize())}}}" for e in envs)
    rules = "".join(rf"\cmidrule(lr){{{2 + 2 * i}-{3 + 2 * i}}}" for i in range(k))
    lines = [
        r"\begin{table}[tb]",
        r"\centering",
        r"\caption{Distance at completion $d_T$ (m), mean (sample std) over start locations: "
        rf"ours beside the paper's (Table~I). IG: naive gain, $\lambda={cfg.lambda_default:g}$. "
        r"$\Delta$NF is computed per start location.}",
        r"\label{tab:darepro-results}",
        rf"\begin{{tabular}}{{@{{}}l{'rr' * k}@{{}}}}",
        r"\toprule",
        rf" & \multicolumn{{{2 * k}}}{{c}}{{Distance at Completion $d_T$ (m)}} \\",
        rf"\cmidrule(lr){{2-{1 + 2 * k}}}",
        rf" & {head} \\",
        rules,
        "Method & " + " & ".join(["Ours", "Paper"] * k) + r" \\",
    ]
    for label in _labels(t):
        lines.append(r"\midrule")
        rows = t[t["label"] == label].set_index("env")
        planner = str(rows["method"].iloc[0])
        cells = [
            _tex_mark(
                mean_std(rows.loc[e, "d_T_mean_m"], rows.loc[e, "d_T_std_m"]), rows.loc[e, "flag"]
            )
            + " & "
            + mean_std(rows.loc[e, "paper_d_T_mean_m"], rows.loc[e, "paper_d_T_std_m"])
            for e in envs
        ]
        name = paper_name(planner) if label == get_planner(planner).label else tex(label)
        lines.append(f"{name} & " + " & ".join(cells) + r" \\")
        if planner != NF.planner:
            cells = [
                mean_std(rows.loc[e, "delta_nf_mean_m"], rows.loc[e, "delta_nf_std_m"])
                + " & "
                + mean_std(
                    rows.loc[e, "paper_delta_nf_mean_m"], rows.loc[e, "paper_delta_nf_std_m"]
                )
                for e in envs
            ]
            lines.append(r"$\Delta$NF & " + " & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    lines += _tex_notes(_notes(t, ["label", "env"]))
    lines.append(r"\end{table}")
    return tex_dashes("\n".join(lines)) + "\n"


def baselines_markdown(t: pd.DataFrame, cfg: AnalysisConfig) -> str:
    """Render the baselines table as Markdown: Table I's columns for every baseline."""
    text = table1_markdown(t, cfg)
    _, _, rest = text.partition("\n")
    caption = (
        "**Baselines.** Distance at completion d_T per method and environment, every "
        "planner at its default parameters, predictions c_p = inf (TSP: the frontier tour "
        "of Kulich et al. 2011; IG-sqrt: λ·sqrt(G) − d of Shrestha et al. 2019). "
        f"{_stats_caption(cfg)} n: finished episodes / starts. The paper has numbers for "
        "NF, DA and IG only (its Table I)."
    )
    return caption + "\n" + rest


def baselines_latex(t: pd.DataFrame, cfg: AnalysisConfig) -> str:
    """Render the baselines table in Table I's layout (booktabs)."""
    text = table1_latex(t, cfg)
    text = text.replace(r"\label{tab:darepro-results}", r"\label{tab:darepro-baselines}")
    return text.replace(
        r"ours beside the paper's (Table~I).",
        r"every planner at its defaults, ours beside the paper's where it has them (Table~I).",
    )


def table2_markdown(t: pd.DataFrame, cfg: AnalysisConfig) -> str:
    """Table II as Markdown: one row per (method, environment, prediction)."""
    env = t["env"].iloc[0] if len(t) else cfg.table2_env
    headers = [
        "Method",
        "Environment",
        "Prediction",
        "d_T ours (m)",
        "d_T paper, office (m)",
        "ratio NF ours",
        "ratio NF paper",
        "ratio clean NF ours",
        "ratio clean NF paper",
        "Δ NF ours (m)",
        "95% CI of Δ (m)",
        "Wilcoxon p",
        "n",
    ]
    rows = [
        [
            str(r["label"]),
            str(r["environment"]),
            str(r["prediction"]),
            _dagger(mean_std(r["d_T_mean_m"], r["d_T_std_m"]), r["flag"], "†"),
            mean_std(r["paper_d_T_mean_m"], r["paper_d_T_std_m"]),
            num(r["ratio_nf"], 3),
            num(r["paper_ratio_nf"], 3),
            num(r["ratio_clean_nf"], 3),
            num(r["paper_ratio_clean_nf"], 3),
            mean_std(r["delta_nf_mean_m"], r["delta_nf_std_m"]),
            interval(r["delta_ci_low_m"], r["delta_ci_high_m"], r["n_paired"]),
            p_value(r["wilcoxon_p"]),
            f"{r['n']}/{r['expected']}",
        ]
        for _, r in t.iterrows()
    ]
    parts = [
        f"**Table II.** d_T with clutter in {env}: the environment clean or cluttered, the "
        "predictions from the clean map or from an independently cluttered one. "
        f"{_stats_caption(cfg)} Ratio NF: over NF in the same condition; ratio clean NF: "
        "over NF in the clean environment. The paper's numbers are its office ones.",
        "",
        markdown(headers, rows, text=3),
    ]
    notes = _notes(t, ["label", "environment", "prediction"])
    if notes:
        parts += ["", "† " + "; ".join(notes)]
    parts += _few_starts(t, "n_paired", "delta_ci_low_m")
    return "\n".join(parts) + "\n"


def table2_latex(t: pd.DataFrame, cfg: AnalysisConfig) -> str:
    """Table II in the paper's layout (booktabs), ours beside the paper's."""
    env = t["env"].iloc[0] if len(t) else cfg.table2_env
    lines = [
        r"\begin{table}[tb]",
        r"\centering",
        rf"\caption{{Distance at completion $d_T$ (m) with clutter ({tex(str(env))}), mean "
        r"(sample std): ours beside the paper's office numbers (Table~II). Ratio: over NF in "
        r"the clean environment.}",
        r"\label{tab:darepro-noise-results}",
        r"\begin{tabular}{@{}lccrrrr@{}}",
        r"\toprule",
        r" & & & \multicolumn{2}{c}{$d_T$ (m)} & \multicolumn{2}{c}{Ratio to clean NF} \\",
        r"\cmidrule(lr){4-5}\cmidrule(lr){6-7}",
        r"Method & Environment & Prediction & Ours & Paper & Ours & Paper \\",
    ]
    for label in _labels(t):
        lines.append(r"\midrule")
        for i, (_, r) in enumerate(t[t["label"] == label].iterrows()):
            name = paper_name(str(r["method"])) if i == 0 else ""
            cells = [
                name,
                str(r["environment"]).capitalize(),
                str(r["prediction"]).capitalize(),
                _tex_mark(mean_std(r["d_T_mean_m"], r["d_T_std_m"]), r["flag"]),
                mean_std(r["paper_d_T_mean_m"], r["paper_d_T_std_m"]),
                num(r["ratio_clean_nf"], 3),
                num(r["paper_ratio_clean_nf"], 3),
            ]
            lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    lines += _tex_notes(_notes(t, ["label", "environment", "prediction"]))
    lines.append(r"\end{table}")
    return tex_dashes("\n".join(lines)) + "\n"


def comparisons_markdown(c: pd.DataFrame, cfg: AnalysisConfig) -> str:
    """Render the paired comparisons as Markdown, one row each."""
    headers = [
        "Experiment",
        "Truth",
        "Prediction",
        "Method",
        "Reference",
        "n",
        "mean Δ (std) (m)",
        "95% CI (m)",
        "Wilcoxon p",
        "Note",
    ]
    rows = [
        [
            str(r["experiment"]),
            str(r["truth"]),
            str(r["prediction"]),
            str(r["method"]),
            _reference(r),
            str(r["n"]),
            mean_std(r["mean_diff_m"], r["std_diff_m"]),
            interval(r["ci_low_m"], r["ci_high_m"], r["n"]),
            p_value(r["wilcoxon_p"]),
            str(r["note"]),
        ]
        for _, r in c.iterrows()
    ]
    if not any(row[-1] for row in rows):  # no comparison needs a note: no empty column
        headers, rows = headers[:-1], [row[:-1] for row in rows]
    head = (
        "**Paired comparisons.** Δ = method minus reference from the same start location "
        f"(finished episodes of both). {_stats_caption(cfg)}"
    )
    tail = "\n".join(_few_starts(c, "n", "ci_low_m"))
    return head + "\n\n" + markdown(headers, rows, text=5) + "\n" + (tail + "\n" if tail else "")


def comparisons_latex(c: pd.DataFrame, cfg: AnalysisConfig) -> str:
    """Render the paired comparisons as a booktabs table."""
    lines = [
        r"\begin{table*}[tb]",
        r"\centering",
        r"\caption{Paired comparisons: $\Delta$ = method minus reference per start location, "
        rf"mean (sample std), 95\% bootstrap interval ({cfg.bootstrap_samples} resamples, "
        rf"seed {cfg.bootstrap_seed}) and Wilcoxon signed-rank $p$.}}",
        r"\label{tab:darepro-comparisons}",
        r"\begin{tabular}{@{}lllllrrrr@{}}",
        r"\toprule",
        r"Experiment & Truth & Prediction & Method & Reference & $n$ & $\Delta$ (m) & "
        r"95\% CI (m) & $p$ \\",
        r"\midrule",
    ]
    for _, r in c.iterrows():
        cells = [
            str(r["experiment"]),
            tex(str(r["truth"])),
            str(r["prediction"]),
            tex(str(r["method"])),
            tex(_reference(r)),
            str(r["n"]),
            mean_std(r["mean_diff_m"], r["std_diff_m"]),
            interval(r["ci_low_m"], r["ci_high_m"], r["n"]).replace(
                f" {FEW_STARTS}", r"\textsuperscript{\ddag}"
            ),
            p_value(r["wilcoxon_p"]),
        ]
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    note = few_starts_note(list(zip(c["n"], c["ci_low_m"], strict=True))) if len(c) else None
    if note:
        text = tex(note.removeprefix(FEW_STARTS).strip())
        lines.append(rf"\par\smallskip\footnotesize\ddag\ {text}")
    lines.append(r"\end{table*}")
    return tex_dashes("\n".join(lines)) + "\n"


def frame_csv(frame: pd.DataFrame) -> str:
    """Return a frame as CSV text: numbers at full precision, NaN as an empty cell."""
    return str(frame.to_csv(index=False, lineterminator="\n"))


def tex_dashes(text: str) -> str:
    """Replace em dashes by LaTeX's ``---``."""
    return text.replace(DASH, "---")


def _reference(r: pd.Series) -> str:
    same = (r["ref_truth"], r["ref_prediction"]) == (r["truth"], r["prediction"])
    return str(r["reference"]) if same else f"{r['reference']} on {r['ref_truth']}"


def _tex_mark(text: str, flag: str) -> str:
    return rf"{text}\textsuperscript{{\dag}}" if flag else text


def _tex_notes(notes: list[str]) -> list[str]:
    if not notes:
        return []
    return [r"\par\smallskip\footnotesize\dag\ " + tex("; ".join(notes))]
