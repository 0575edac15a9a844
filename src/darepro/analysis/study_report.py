"""``STUDY.md``: the map study's answer, written from its tables and nothing else.

:func:`study_markdown` takes the study's design and its two summary tables (the ratios
and the connectivity correlations of :mod:`darepro.analysis.study`, as read back from
their CSV files) and writes every sentence from them, so that the text cannot say what
the numbers do not: a test regenerates it from the committed tables.

How a verdict is reached (the words the report uses):

* **shorter on every map**: the planner's mean d_T over the starts of a map is below NF's
  on every compared map; **on most maps**: the exact 95% interval of the share of maps
  where it is shorter lies above 1/2, yet some maps are longer; **on no clear majority**:
  the interval contains 1/2; **longer on most maps**: the interval lies below 1/2 (and
  mirrored for "longer", the paper's statement about IG);
* a rank correlation **rises** (falls) with a measure when its bootstrap 95% interval lies
  above (below) zero over at least :data:`MIN_TREND_MAPS` maps, and **shows no clear trend**
  otherwise; it **cannot be judged** on fewer maps, and is **undefined** when the measure or
  the gain is the same on every map;
* between families, the paper orders the gain of DA over NF by its Table I
  (``1 - d_T(DA) / d_T(NF)`` per environment) and calls the office the most complex; the
  study's order is that of the families' median gains.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from darepro.analysis.paper import load_paper_values
from darepro.analysis.study import MEASURES, POOLED, two_decimals
from darepro.analysis.table_text import DASH, markdown, p_value
from darepro.experiments import DA, IG, NF
from darepro.sim.planners import get_planner
from darepro.study import PAPER, Family, Study

CONNECTIVITY = "loops_per_100m2"
"""The measure the answer reads as the paper's "connectivity" (the others are tabulated)."""


def _label(planner: str) -> str:
    return get_planner(planner).label or planner.upper()


def _protocol(protocol: str) -> str:
    return {PAPER: "the paper protocol", "public_code": "the public code's protocol"}.get(
        protocol, f"protocol {protocol}"
    )


def family_noun(f: Family) -> str:
    """How the text names a family's maps: ``offices``, ``mazes``, ``mylab maps``."""
    if f.generator is not None and f.generator == f.name:
        return f"{f.name}s"
    return f"{f.name} maps"


def _pct(x: float) -> str:
    return DASH if not math.isfinite(x) else f"{100.0 * x:.0f}%"


def _r3(x: float) -> str:
    return DASH if not math.isfinite(x) else f"{x:.3f}"


def _r2(x: float) -> str:
    return DASH if not math.isfinite(x) else two_decimals(x)


def majority(row: Mapping[str, Any], longer: bool = False) -> str:
    """Return the verdict on "shorter" (``longer=True``: "longer") of a ratios row.

    >>> majority({"maps": 10, "shorter": 10, "longer": 0, "share_ci_low": 0.69,
    ...           "share_ci_high": 1.0})
    'every map'
    >>> majority({"maps": 10, "shorter": 3, "longer": 7, "share_ci_low": 0.07,
    ...           "share_ci_high": 0.65}, longer=True)
    'no clear majority'
    """
    n = int(row["maps"])
    if n == 0:
        return "no map"
    k = int(row["longer"] if longer else row["shorter"])
    lo, hi = float(row["share_ci_low"]), float(row["share_ci_high"])
    if longer:  # the share of longer maps is 1 - share shorter only without ties
        lo, hi = _share_longer_interval(k, n)
    if k == n:
        return "every map"
    if lo > 0.5:
        return "most maps"
    if hi < 0.5:
        return "a minority of maps"
    return "no clear majority"


def _share_longer_interval(k: int, n: int) -> tuple[float, float]:
    from darepro.analysis.study import share_interval

    return share_interval(k, n)


MIN_TREND_MAPS = 10
"""Fewer maps than this tell no trend, whatever their interval: a percentile bootstrap of a
rank correlation over 3 maps can be a single point."""


def trend(row: Mapping[str, Any]) -> str:
    """Return the verdict on a correlation row (module docstring).

    ``rises``, ``falls``, ``shows no clear trend``, ``cannot be judged on N maps`` (fewer
    than :data:`MIN_TREND_MAPS`) or ``is undefined``.

    >>> trend({"rho": -1.0, "rho_ci_low": -1.0, "rho_ci_high": -1.0, "maps": 3})
    'cannot be judged on 3 maps'
    """
    rho, lo, hi = float(row["rho"]), float(row["rho_ci_low"]), float(row["rho_ci_high"])
    if not math.isfinite(rho):
        return "is undefined"
    if int(row["maps"]) < MIN_TREND_MAPS:
        return f"cannot be judged on {int(row['maps'])} maps"
    if lo > 0.0:
        return "rises"
    if hi < 0.0:
        return "falls"
    return "shows no clear trend"


def _rows(t: pd.DataFrame, **where: str) -> pd.DataFrame:
    sel = t
    for k, v in where.items():
        sel = sel[sel[k] == v]
    return sel


def _one(t: pd.DataFrame, **where: str) -> Mapping[str, Any] | None:
    sel = _rows(t, **where)
    return None if sel.empty else sel.iloc[0].to_dict()


def _join(parts: Sequence[str]) -> str:
    parts = list(parts)
    if len(parts) <= 1:
        return "".join(parts)
    return ", ".join(parts[:-1]) + " and " + parts[-1]


# --------------------------------------------------------------------------------------
# The design


def _maps(n: int) -> str:
    """``1 map``, ``3 maps``."""
    return f"{n} map" if n == 1 else f"{n} maps"


def design_line(study: Study) -> str:
    """One paragraph: the families, their sizes and seeds, the starts, the runs.

    Planners of a protocol that run on the same maps are named together: "NF and DA on
    every map, IG on the first 20 of each family".
    """
    fams = []
    for f in study.families:
        n = len(f.maps)
        if f.generator is not None:
            seeds = [m.seed for m in f.maps if m.seed is not None]
            fams.append(
                f"{n} {family_noun(f) if n != 1 else f.name} generated by `darepro make-map "
                f"{f.generator}` (seeds {min(seeds)} to {max(seeds)})"
            )
        else:
            fams.append(f"{_maps(n)} of the {f.name} family from the folder `{f.folder}`")
    runs = []
    for protocol in study.protocols:
        by_maps: dict[int | None, list[str]] = {}
        for planner in study.planners(protocol):
            by_maps.setdefault(study.run(protocol, planner).maps, []).append(_label(planner))
        parts = [
            f"{_join(labels)} on "
            + ("every map" if n is None else f"the first {_maps(n)} of each family")
            for n, labels in by_maps.items()
        ]
        runs.append(f"{_protocol(protocol)}, {', '.join(parts)}")
    starts = f"{study.starts} start location{'s' if study.starts != 1 else ''}"
    return (
        f"**Design.** {_join(fams)}; {starts} per map, the same for every planner of a "
        f"protocol; under {'; under '.join(runs)}: {study.episodes} episodes in all "
        "(the study's config: `design.yaml`)."
    )


# --------------------------------------------------------------------------------------
# Sentences


def _share_sentence(ratios: pd.DataFrame, study: Study, protocol: str, planner: str) -> str:
    longer = planner == IG
    word = "longer" if longer else "shorter"
    parts, meds = [], []
    for f in study.families:
        r = _one(ratios, family=f.name, protocol=protocol, planner=planner)
        if r is None or int(r["maps"]) == 0:
            continue
        k = int(r["longer"] if longer else r["shorter"])
        parts.append(f"{k} of {int(r['maps'])} {family_noun(f)}")
        meds.append(_r3(float(r["median_ratio"])))
    if not parts:
        return ""
    return (
        f"{_label(planner)} is {word} than {_label(study.baseline)} on {_join(parts)} "
        f"(median {_label(planner)}/{_label(study.baseline)} ratio {_join(meds)})"
    )


def _trend_sentence(conn: pd.DataFrame, study: Study, protocol: str, planner: str) -> str:
    """``DA's gain over NF shows no clear trend in the offices (ρ = ...) and the caves ...``.

    Families with the same verdict are named together, in config order; the pooled
    correlation comes last.
    """
    groups: dict[str, list[str]] = {}
    for f in study.families:
        r = _one(conn, family=f.name, protocol=protocol, planner=planner, measure=CONNECTIVITY)
        if r is not None:
            groups.setdefault(trend(r), []).append(f"the {family_noun(f)} ({_rho(r)})")
    parts = [f"{verdict} in {_join(where)}" for verdict, where in groups.items()]
    pooled = _one(conn, family=POOLED, protocol=protocol, planner=planner, measure=CONNECTIVITY)
    if pooled is not None:
        parts.append(f"{trend(pooled)} over all maps pooled ({_rho(pooled, maps=True)})")
    return f"{_label(planner)}'s gain over {_label(study.baseline)} {_join(parts)}"


def _rho(r: Mapping[str, Any], maps: bool = False) -> str:
    """``ρ = 0.12 [-0.20, 0.41]`` (and the number of maps), or why it is undefined."""
    if not math.isfinite(float(r["rho"])):
        return str(r["note"]) or "ρ undefined"
    text = (
        f"ρ = {_r2(float(r['rho']))} [{_r2(float(r['rho_ci_low']))}, "
        f"{_r2(float(r['rho_ci_high']))}]"
    )
    return f"{text}, {_maps(int(r['maps']))}" if maps else text


def answer(ratios: pd.DataFrame, conn: pd.DataFrame, study: Study) -> str:
    """Return the answer in one paragraph: shares per family and protocol, then the trend."""
    sentences = []
    for protocol in study.protocols:
        parts = [
            s
            for p in study.planners(protocol)
            if p != study.baseline and (s := _share_sentence(ratios, study, protocol, p))
        ]
        if parts:
            sentences.append(f"Under {_protocol(protocol)}, {'; '.join(parts)}.")
    for protocol in study.protocols:
        if DA in study.planners(protocol):
            sentences.append(
                f"With connectivity read as loops per 100 m² of interior, under "
                f"{_protocol(protocol)} {_trend_sentence(conn, study, protocol, DA)}."
            )
    contra = contradictions(ratios, conn, study)
    if contra:
        sentences.append("Where this contradicts the paper: " + "; ".join(contra) + ".")
    else:
        sentences.append("Nothing here contradicts the paper's statements on Table I.")
    return " ".join(sentences)


def _paper_gains(study: Study) -> dict[str, float]:
    """DA's gain over NF per environment of the paper's Table I (office, cave, maze)."""
    pv = load_paper_values()
    out = {}
    for env in pv.table1_environments:
        nf, da = pv.table1(NF, env), pv.table1(DA, env)
        if nf is not None and da is not None:
            out[env] = 1.0 - da.mean / nf.mean
    return out


def family_order(ratios: pd.DataFrame, study: Study, protocol: str) -> list[tuple[str, float]]:
    """Return the paper's generated families by DA's median gain, largest first."""
    paper = _paper_gains(study)
    out = []
    for f in study.families:
        if f.generator not in paper or f.generator != f.name:
            continue
        r = _one(ratios, family=f.name, protocol=protocol, planner=DA)
        if r is not None and int(r["maps"]):
            out.append((f.name, 1.0 - float(r["median_ratio"])))
    return sorted(out, key=lambda x: -x[1])


def contradictions(ratios: pd.DataFrame, conn: pd.DataFrame, study: Study) -> list[str]:
    """Each place where the numbers go against the paper's statements, as a clause."""
    out = []
    for protocol in study.protocols:
        for planner, longer in ((DA, False), (IG, True)):
            if planner not in study.planners(protocol) or planner == study.baseline:
                continue
            for f in study.families:
                r = _one(ratios, family=f.name, protocol=protocol, planner=planner)
                if r is None or int(r["maps"]) == 0:
                    continue
                verdict = majority(r, longer=longer)
                word = "longer" if longer else "shorter"
                k = int(r["longer"] if longer else r["shorter"])
                other = int(r["shorter"] if longer else r["longer"])
                where = f"under {_protocol(protocol)} {_label(planner)}"
                if verdict == "most maps":
                    out.append(
                        f"{where} is {word} than {_label(study.baseline)} on most "
                        f"{family_noun(f)} but not on every one ({other} of {int(r['maps'])} "
                        f"{'is' if other == 1 else 'are'} {'shorter' if longer else 'longer'})"
                    )
                elif verdict != "every map":
                    out.append(
                        f"{where} is {word} than {_label(study.baseline)} on only {k} of "
                        f"{int(r['maps'])} {family_noun(f)} ({verdict}), not consistently"
                    )
        if DA in study.planners(protocol):
            for f in study.families:
                r = _one(conn, family=f.name, protocol=protocol, planner=DA, measure=CONNECTIVITY)
                if r is not None and trend(r) == "falls":
                    out.append(
                        f"under {_protocol(protocol)} DA's gain falls as loops per 100 m² rise "
                        f"in the {family_noun(f)} ({_rho(r)})"
                    )
            order = family_order(ratios, study, protocol)
            paper = sorted(_paper_gains(study).items(), key=lambda x: -x[1])
            mine = [n for n, _ in order]
            theirs = [n for n, _ in paper if n in mine]
            if len(mine) >= 2 and mine != theirs:
                out.append(
                    f"under {_protocol(protocol)} the families rank by DA's median gain over "
                    f"NF as {', '.join(f'{n} {_pct(g)}' for n, g in order)}, where the "
                    "paper's Table I ranks its maps "
                    f"{', '.join(f'{n} {_pct(g)}' for n, g in paper)}"
                )
    return out


# --------------------------------------------------------------------------------------
# Tables


def ratios_markdown(ratios: pd.DataFrame, study: Study) -> str:
    """Return the ratios table as Markdown."""
    headers = [
        "family",
        "protocol",
        "ratio",
        "maps",
        "shorter",
        "share shorter [95% CI]",
        "median ratio [95% CI]",
        "range",
        "mean Δ d_T (m) [95% CI]",
        "Wilcoxon p",
    ]
    body = []
    for r in ratios.to_dict("records"):
        body.append(
            [
                str(r["family"]),
                str(r["protocol"]),
                f"{_label(str(r['planner']))}/{_label(str(r['baseline']))}",
                str(int(r["maps"]))
                + (f" (+{int(r['excluded'])} excluded)" if int(r["excluded"]) else ""),
                str(int(r["shorter"])),
                f"{_pct(float(r['share_shorter']))} [{_pct(float(r['share_ci_low']))}, "
                f"{_pct(float(r['share_ci_high']))}]",
                f"{_r3(float(r['median_ratio']))} [{_r3(float(r['median_ci_low']))}, "
                f"{_r3(float(r['median_ci_high']))}]",
                f"{_r3(float(r['min_ratio']))} to {_r3(float(r['max_ratio']))}",
                f"{float(r['mean_delta_m']):.1f} [{float(r['delta_ci_low_m']):.1f}, "
                f"{float(r['delta_ci_high_m']):.1f}]"
                if math.isfinite(float(r["mean_delta_m"]))
                else DASH,
                p_value(float(r["wilcoxon_p"])),
            ]
        )
    return markdown(headers, body, text=3)


def connectivity_markdown(conn: pd.DataFrame, planner: str) -> str:
    """Return the connectivity table of one planner as Markdown."""
    titles = {m.column: m.title for m in MEASURES}
    headers = ["protocol", "family", "measure", "maps", "range", "ρ [95% CI]", "p", "trend"]
    body = []
    for r in conn[conn["planner"] == planner].to_dict("records"):
        body.append(
            [
                str(r["protocol"]),
                str(r["family"]),
                titles.get(str(r["measure"]), str(r["measure"])),
                str(int(r["maps"])),
                f"{float(r['measure_min']):.4g} to {float(r['measure_max']):.4g}"
                if math.isfinite(float(r["measure_min"]))
                else DASH,
                f"{_r2(float(r['rho']))} [{_r2(float(r['rho_ci_low']))}, "
                f"{_r2(float(r['rho_ci_high']))}]"
                if math.isfinite(float(r["rho"]))
                else (str(r["note"]) or DASH),
                p_value(float(r["p"])),
                trend(r),
            ]
        )
    return markdown(headers, body, text=3)


# --------------------------------------------------------------------------------------
# The document


def study_markdown(
    study: Study, ratios: pd.DataFrame, conn: pd.DataFrame, samples: int, seed: int
) -> str:
    """Return the whole ``STUDY.md``."""
    pv = load_paper_values()
    nf, da, ig = _label(NF), _label(DA), _label(IG)
    paper = sorted(_paper_gains(study).items(), key=lambda x: -x[1])
    paper_order = ", ".join(f"{n} {_pct(g)}" for n, g in paper)
    lines = [
        "# The map study: distance advantage on many floor plans",
        "",
        answer(ratios, conn, study),
        "",
        design_line(study),
        "",
        "## What the paper says",
        "",
        f"* {pv.statement('da_shorter_than_nf').cited}",
        f"* {pv.statement('ig_longer_than_nf').cited}",
        f"* {pv.statement('office_percentages').cited}",
        "",
        "The paper's Table I rests on one map per environment and 10 starts. Here every "
        "map of a family is a sample of its generator, each with its own seed; a planner's "
        "d_T on a map is its mean over the map's starts, and its ratio to "
        f"{nf} is that mean over {nf}'s on the same map under the same protocol.",
        "",
        "## The distance ratio, map by map",
        "",
        ratios_markdown(ratios, study),
        "",
        f"*Table 1.* Per family and protocol, the per-map d_T ratio of each planner to {nf} "
        f"over the maps where every start of both finished (excluded: maps with an "
        f"unfinished episode). *shorter*: maps where the ratio is below 1, with the exact "
        f"(Clopper-Pearson) 95% interval of their share; *median ratio*: with a percentile "
        f"bootstrap 95% interval ({samples} resamples of the maps, seed {seed}); *mean Δ*: "
        f"the mean over maps of the difference of the per-map mean d_T to {nf}'s, with its "
        f"bootstrap interval; *Wilcoxon p*: two-sided signed-rank test of those differences "
        f"over maps (a paired test: each map is its own pair). {POOLED}: every family's "
        "maps together. CSV: `tables/ratios.csv`; per map: `tables/maps.csv`; per "
        "episode: `tables/episodes.csv`.",
        "",
        "![The per-map d_T ratio to NF](figures/ratios.png)",
        "",
        f"*Figure 1.* One point per map: its {da}/{nf} and {ig}/{nf} ratio of mean d_T; "
        "the black bar is the median over maps and the black line its bootstrap 95% "
        "interval; below the dashed line the planner is shorter than "
        f"{nf}. Rows: protocols; columns: families.",
        "",
        "## The gain against connectivity",
        "",
        connectivity_markdown(conn, DA),
        "",
        f"*Table 2.* Spearman's rank correlation ρ between {da}'s gain over {nf} on a map "
        f"(1 − its d_T ratio: the share of {nf}'s path it saves) and each measure of the "
        "map from `darepro map-info` (loops: independent cycles of the free space; dead "
        "ends: end points of the interior's pruned skeleton; per 100 m² of interior "
        f"area), with a percentile bootstrap 95% interval ({samples} resamples of the maps, "
        f"seed {seed}) and its p-value; *trend*: rises or falls when the interval excludes "
        f"zero. {POOLED} mixes families, so it also measures how the families differ. "
        "CSV: `tables/connectivity.csv` (every planner); the maps' measures: "
        "`tables/map_info.csv`.",
        "",
        "![DA's gain against connectivity](figures/connectivity.png)",
        "",
        f"*Figure 2.* {da}'s gain over {nf} per map against loops per 100 m², dead ends "
        "per 100 m² and interior area; colours are families, the legend gives each "
        "family's ρ. Rows: protocols.",
        "",
        "## How the verdicts are reached",
        "",
        "A planner is shorter than NF *on every map* when its mean d_T is below NF's on "
        "each compared map, *on most maps* when the 95% interval of the share of such maps "
        "lies above one half, on *no clear majority* when it contains one half. The paper's "
        '"consistently" is contradicted for a family and protocol when there is no clear '
        "majority or a minority; a trend with connectivity is claimed only when the "
        f"bootstrap interval of ρ excludes zero, over at least {MIN_TREND_MAPS} maps. "
        "Between families, the study's order of "
        "DA's median gain is compared with the order of the paper's Table I gains "
        f"({paper_order}).",
        "",
    ]
    return "\n".join(lines)
