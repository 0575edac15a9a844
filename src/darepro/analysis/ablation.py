"""The protocol ablation: what each difference of the authors' public code does to d_T.

Ten *switches* (:data:`SWITCHES`, made from the rules' registry
:mod:`darepro.sim.rules.registry`) take darepro's simulator from the paper protocol to the
protocol of the authors' public re-implementation (``protocols/public_code.yaml``, which
drives the robot as that program does, step for step: ``darepro conformance``). The
ablation runs NF, DA and IG over the start locations for

* ``paper``: the paper protocol; ``public``: every switch on;
* ``paper+S``: the paper protocol with switch ``S`` alone on (departs from ``paper``);
* ``public-S``: the public protocol with ``S`` alone off (departs from ``public``).

Darepro's unobservable-cell guard stays on unless both the mapping and the frontier switch
are (:data:`UNOBSERVABLE_OFF_WITH`). A switch that cannot change a planner's episodes is not
run for it: a switch of a planner-specific rule for the planners that do not read it (the
IG switch, score form, gain location, lambda and gain estimator, for NF and DA; the
candidates for NF), and the prediction extent for NF while its paths use the known map only
(NF reads predictions through its paths alone).
Those rows reuse the episodes of the same effective protocol (:func:`signature`).

The table (:func:`ablation_table`) has, per row and planner, d_T mean (sample std), the
ratio to NF under the same row, the difference to the row it departs from with a 95%
bootstrap interval (paired by start; unpaired when the start locations differ, that is for
the starts switch), the paper's claim DA < NF < IG checked on the row's means, and the
Fig. 4 frontier-peak ratio NF / DA.
"""

from __future__ import annotations

import dataclasses
import json
import math
import typing
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from darepro.analysis.curves import distance_grid, peak_mean_frontier, read_curve
from darepro.analysis.stats import MIN_INTERVAL_STARTS, compare, mean_std, paired_differences
from darepro.analysis.table_text import FEW_STARTS, few_starts_note
from darepro.config import EpisodeConfig
from darepro.errors import DareproError
from darepro.experiments import DA, IG, NF, PAPER_METHODS
from darepro.sim.planners import get_planner
from darepro.sim.rules.registry import (
    RULES,
    follower_settings,
    rule_named,
    rule_of_key,
    rules_of_switch,
)
from darepro.sim.rules.registry import SWITCHES as RULE_SWITCHES
from darepro.sim.rules.registry import Switch as RuleSwitch

PLANNERS = PAPER_METHODS


@dataclass(frozen=True)
class Switch:
    """One difference between the paper protocol and the public code's (an ablation switch).

    Made from the rules' registry (:data:`darepro.sim.rules.SWITCHES`), never written here.

    Attributes
    ----------
    key : str
        Short name (paths, row names).
    label : str
        What it does, for tables and figures.
    paper, public : mapping of str to value
        Dotted config keys (``darepro episode --set``) and their values in each protocol:
        the keys of the rules it turns whose values differ, and the parameters of the
        planners that read them.
    rules : tuple of str
        The rules it turns.
    planner_rules : frozenset of str
        Those of its rules that only the planners declaring them read
        (:attr:`~darepro.sim.planners.PlannerSpec.rules`); empty when it can change every
        planner's episodes.

    """

    key: str
    label: str
    paper: Mapping[str, Any]
    public: Mapping[str, Any]
    rules: tuple[str, ...]
    planner_rules: frozenset[str] = frozenset()

    def affects(self, planner: str) -> bool:
        """Whether the switch can change ``planner``'s episodes (its rules are read by it)."""
        if not self.planner_rules:
            return True
        return bool(self.planner_rules & set(get_planner(planner).rules))


def _switch(s: RuleSwitch) -> Switch:
    paper: dict[str, Any] = {}
    public: dict[str, Any] = {}
    rules = rules_of_switch(s)
    keys = [k for r in rules for k in r.keys]
    sections = list(dict.fromkeys(k.split(".")[0] for k in keys))
    # the keys in the order of their sections in the switch, then of the config's fields
    for k in sorted(keys, key=lambda k: (sections.index(k.split(".")[0]), _field_index(k))):
        rule = rule_named(rule_of_key(k))
        a, b = rule.paper()[k], rule.public()[k]
        if a != b:
            paper[k], public[k] = a, b
    for r in rules:
        for k, (pa, pb) in r.planner_params.items():
            paper[k], public[k] = pa, pb
    specific = frozenset(r.name for r in rules if r.planner_specific)
    return Switch(s.name, s.label, paper, public, s.rules, specific)


def _field_index(key: str) -> int:
    """Return the position of a dotted key's field in its section's dataclass."""
    section, name = key.split(".")
    cls = typing.get_type_hints(EpisodeConfig)[section]
    return [f.name for f in dataclasses.fields(cls)].index(name)


SWITCHES: tuple[Switch, ...] = tuple(_switch(s) for s in RULE_SWITCHES)
KEYS = tuple(s.key for s in SWITCHES)
UNOBSERVABLE_OFF_WITH = frozenset(next(r.follows for r in RULES if r.follows))
"""Darepro's unobservable-cell guard (``protocol.unobservable = "mark"``) keeps an episode
finite wherever some cell can never be observed; the public code has no such guard and
needs none with both its mapping and its frontier rule, but either rule alone with
darepro's other can leave a frontier for ever (the rules' registry requires both for the
guard to be off: :data:`darepro.sim.rules.REQUIREMENTS`). So the guard is off exactly in
the rows with both switches on (:func:`~darepro.sim.rules.registry.follower_settings`)."""
BY_KEY = {s.key: s for s in SWITCHES}


@dataclass(frozen=True)
class Row:
    """One protocol of the ablation.

    Attributes
    ----------
    name : str
        ``paper``, ``public``, ``paper+KEY`` or ``public-KEY``.
    on : frozenset of str
        Switches on.
    departs_from : str or None
        The row it differs from by one switch (None for ``paper``; ``paper`` for ``public``).
    switch : str or None
        That switch (None for ``paper`` and ``public``).

    """

    name: str
    on: frozenset[str]
    departs_from: str | None
    switch: str | None


def rows() -> list[Row]:
    """Every row of the ablation, in table order."""
    every = frozenset(KEYS)
    out = [Row("paper", frozenset(), None, None), Row("public", every, "paper", None)]
    out += [Row(f"paper+{k}", frozenset({k}), "paper", k) for k in KEYS]
    out += [Row(f"public-{k}", every - {k}, "public", k) for k in KEYS]
    return out


def row_by_name(name: str) -> Row:
    """Return the row called ``name``."""
    for r in rows():
        if r.name == name:
            return r
    raise DareproError(f"ablation: no row named {name!r}")


def effective(on: Iterable[str], planner: str) -> frozenset[str]:
    """Return the switches of ``on`` that can change ``planner``'s episodes (module doc)."""
    eff = {k for k in on if BY_KEY[k].affects(planner)}
    if not get_planner(planner).predicts() and "paths" not in eff:
        eff.discard("extent")  # the extent of the predictions changes only their readers
    return frozenset(eff)


def signature(on: Iterable[str], planner: str) -> str:
    """Directory name of a protocol for ``planner``: its effective switches, or ``paper``."""
    eff = effective(on, planner)
    return "-".join(k for k in KEYS if k in eff) or "paper"


def parse_signature(sig: str) -> frozenset[str]:
    """Inverse of :func:`signature` (``paper`` is the empty set)."""
    if sig == "paper":
        return frozenset()
    keys = sig.split("-")
    bad = [k for k in keys if k not in BY_KEY]
    if bad:
        raise DareproError(f"ablation: unknown switch {bad[0]!r} in {sig!r}; expected {KEYS}")
    return frozenset(keys)


def settings(on: Iterable[str], planner: str) -> list[str]:
    """``--set KEY=VALUE`` assignments of a protocol for ``planner``, every switch explicit.

    The unobservable guard follows the mapping and frontier switches (module docstring).
    """
    on = frozenset(on)
    own = get_planner(planner).plain_params()
    values: dict[str, Any] = {}
    for s in SWITCHES:
        values.update(s.public if s.key in on else s.paper)
    values.update(follower_settings(on))
    out = []
    for key, value in values.items():
        if key.startswith("planner.params.") and key.split(".")[-1] not in own:
            continue
        out.append(f"{key}={json.dumps(value) if isinstance(value, str) else value}")
    return out


def episode_args(
    env_map: str, planner: str, sig: str, starts: Sequence[int], out: str
) -> list[str]:
    """Arguments of ``darepro episode`` for one job: every start of one protocol and planner."""
    args = [
        "--map",
        env_map,
        "--planner",
        planner,
        "--start",
        ",".join(map(str, starts)),
        "--seed",
        "0",
        "--out",
        out,
    ]
    for a in settings(parse_signature(sig), planner):
        args += ["--set", a]
    return args


def jobs(envs: Sequence[str]) -> list[tuple[str, str, str]]:
    """Every distinct (env, planner, signature) the ablation needs."""
    seen: dict[tuple[str, str, str], None] = {}
    for env in envs:
        for r in rows():
            for p in PLANNERS:
                seen[(env, p, signature(r.on, p))] = None
    return list(seen)


# --------------------------------------------------------------------------------------
# The table


def _read_runs(
    root: Path, env: str, planner: str, sig: str, starts: int, allow_missing: bool = False
) -> pd.DataFrame:
    """Read the run's episodes, one line per start; empty if ``allow_missing`` and one is absent.

    A run counts only whole: with a start missing, its other starts are left out as well,
    so that every difference in the table stays paired over the same start locations.
    """
    recs = []
    for k in range(starts):
        path = root / env / planner / sig / f"s{k}" / "result.json"
        if allow_missing and not path.exists():
            return pd.DataFrame(columns=["start", "d_T_m", "finished", "start_xy", "result"])
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise DareproError(f"{path}: cannot read the ablation episode ({exc})") from exc
        recs.append(
            {
                "start": k,
                "d_T_m": float(doc["d_T_m"]),
                "finished": doc["termination"] == "no_reachable_frontier",
                # in metres: the walls switch moves the grid's frame, not the start
                "start_xy": tuple(doc.get("start", {}).get("xy_m", ())),
                "result": str(path),
            }
        )
    return pd.DataFrame.from_records(recs)


def _same_starts(a: pd.Series, b: pd.Series) -> bool:
    """Whether two runs start from the same places (metres, to 1e-9 m), start by start."""
    return len(a) == len(b) and all(
        len(p) == len(q) and np.allclose(p, q, rtol=0.0, atol=1e-9)
        for p, q in zip(a, b, strict=True)
    )


def _unpaired_ci(a: np.ndarray, b: np.ndarray, samples: int, seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    ma = a[rng.integers(0, a.size, size=(samples, a.size))].mean(axis=1)
    mb = b[rng.integers(0, b.size, size=(samples, b.size))].mean(axis=1)
    low, high = np.percentile(ma - mb, [2.5, 97.5])
    return float(low), float(high)


def ablation_table(
    episodes_root: str | Path,
    env: str,
    starts: int,
    samples: int = 10000,
    seed: int = 0,
    allow_missing: bool = False,
) -> pd.DataFrame:
    """Return the ablation table of one environment, one line per (row, planner).

    With ``allow_missing``, a run (row, planner) with an episode missing is reported as not
    run (``n`` = 0, no statistics; ``claims`` and ``peak_ratio_nf_da`` empty on rows that
    lack NF, DA or IG) instead of raising; that is for a partial ablation, e.g. one stopped
    part way or run with ``snakemake --keep-going``.

    Columns: ``row``, ``switch``, ``departs_from``, ``planner``, ``n``, ``unfinished``,
    ``mean_m``, ``std_m``, ``ratio_nf``, ``delta_m``, ``ci_low_m``, ``ci_high_m``,
    ``paired``, ``claims`` (DA < NF < IG on this row's means, repeated on its lines),
    ``peak_ratio_nf_da`` (Fig. 4: peak of NF's mean frontier curve over DA's).
    """
    root = Path(episodes_root)
    runs = {
        (r.name, p): _read_runs(root, env, p, signature(r.on, p), starts, allow_missing)
        for r in rows()
        for p in PLANNERS
    }
    lines = []
    for r in rows():
        have = {p: len(runs[(r.name, p)]) > 0 for p in PLANNERS}
        means = {
            p: mean_std(runs[(r.name, p)]["d_T_m"])[0] if have[p] else math.nan for p in PLANNERS
        }
        claims = bool(means[DA] < means[NF] < means[IG]) if all(have.values()) else None
        peak = math.nan
        if have[NF] and have[DA]:
            nf_da = [read_curve(f) for p in (NF, DA) for f in runs[(r.name, p)]["result"]]
            grid = distance_grid(nf_da)
            nf_c = [read_curve(f) for f in runs[(r.name, NF)]["result"]]
            da_c = [read_curve(f) for f in runs[(r.name, DA)]["result"]]
            peak = peak_mean_frontier(nf_c, grid) / peak_mean_frontier(da_c, grid)
        for p in PLANNERS:
            cur = runs[(r.name, p)]
            mean, std = mean_std(cur["d_T_m"]) if have[p] else (math.nan, math.nan)
            delta = low = high = math.nan
            paired = True
            ref = runs[(r.departs_from, p)] if r.departs_from is not None else cur.iloc[:0]
            if have[p] and len(ref) > 0:
                paired = _same_starts(cur["start_xy"], ref["start_xy"])
                if paired:
                    c = compare(paired_differences(cur, ref), samples, seed)
                    delta, low, high = c.mean, c.ci_low, c.ci_high
                else:
                    a = cur["d_T_m"].to_numpy(float)
                    b = ref["d_T_m"].to_numpy(float)
                    delta = float(a.mean() - b.mean())
                    low, high = _unpaired_ci(a, b, samples, seed)
            lines.append(
                {
                    "env": env,
                    "row": r.name,
                    "switch": r.switch or "",
                    "departs_from": r.departs_from or "",
                    "planner": p,
                    "n": len(cur),
                    "unfinished": int((~cur["finished"]).sum()),
                    "mean_m": mean,
                    "std_m": std,
                    "ratio_nf": mean / means[NF],
                    "delta_m": delta,
                    "ci_low_m": low,
                    "ci_high_m": high,
                    "paired": paired,
                    "claims": claims,
                    "peak_ratio_nf_da": peak,
                }
            )
    return pd.DataFrame.from_records(lines)


def _fmt(v: float, digits: int = 1) -> str:
    return "" if not math.isfinite(v) else f"{v:.{digits}f}"


def table_markdown(table: pd.DataFrame) -> str:
    """Return the ablation table as Markdown: one line per row, NF / DA / IG side by side."""
    head = (
        "| row | switch | NF d_T (m) | DA d_T (m) | IG d_T (m) | DA/NF | IG/NF "
        "| Δ NF vs base [95% CI] | Δ DA | Δ IG | DA < NF < IG | frontier peak NF/DA |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    out = [head]
    for (_env, name), g in table.groupby(["env", "row"], sort=False):
        by = {r["planner"]: r for _, r in g.iterrows()}
        first = by[NF]
        label = BY_KEY[first["switch"]].label if first["switch"] else ""
        base = f" vs {first['departs_from']}" if first["departs_from"] else ""
        out.append(
            f"| {name} | {label}{base} | {_cell(by[NF])} | {_cell(by[DA])} "
            f"| {_cell(by[IG])} | {_fmt(by[DA]['ratio_nf'], 3)} "
            f"| {_fmt(by[IG]['ratio_nf'], 3)} "
            f"| {_delta(by[NF])} | {_delta(by[DA])} | {_delta(by[IG])} "
            f"| {_claims(first['claims'])} | {_fmt(first['peak_ratio_nf_da'], 2)} |\n"
        )
    shown = table[table["departs_from"].astype(bool) & (table["n"] >= 2)]
    few = few_starts_note(list(zip(shown["n"], shown["ci_low_m"], strict=True)))
    return "".join(out) + (f"\n{few}\n" if few else "")


def gap_markdown(table: pd.DataFrame) -> str:
    """Return how much of the gap between the two protocols each switch carries, as Markdown.

    Per planner, the gap is the public protocol's mean d_T minus the paper protocol's. A
    switch's share is measured twice: switched on alone (``paper+S`` minus ``paper``) and
    switched on last (``public`` minus ``public-S``). Where the rules did not interact the
    two would agree and the shares would add up to the gap; the last line says how far
    each sum is from it.
    """
    out = []
    for env, g in table.groupby("env", sort=False):
        mean = {(r["row"], r["planner"]): float(r["mean_m"]) for _, r in g.iterrows()}
        gap = {
            p: mean.get(("public", p), math.nan) - mean.get(("paper", p), math.nan)
            for p in PLANNERS
        }
        head = " | ".join(f"{p.upper()} alone | {p.upper()} last" for p in PLANNERS)
        out.append(f"#### {env}: the gap, public minus paper\n\n")
        out.append("| switch | " + head + " |\n|---|" + "---|" * (2 * len(PLANNERS)) + "\n")
        gaps = [c for p in PLANNERS for c in (f"{_fmt(gap[p])} m", "")]
        out.append("| (the gap) | " + " | ".join(gaps) + " |\n")
        sums = {p: [0.0, 0.0] for p in PLANNERS}
        for key in KEYS:
            cells = []
            for p in PLANNERS:
                alone = mean.get((f"paper+{key}", p), math.nan) - mean.get(("paper", p), math.nan)
                last = mean.get(("public", p), math.nan) - mean.get((f"public-{key}", p), math.nan)
                sums[p][0] += alone if math.isfinite(alone) else 0.0
                sums[p][1] += last if math.isfinite(last) else 0.0
                cells += [_share(alone, gap[p]), _share(last, gap[p])]
            out.append(f"| {key} | " + " | ".join(cells) + " |\n")
        rest = []
        for p in PLANNERS:
            rest += [_share(gap[p] - sums[p][0], gap[p]), _share(gap[p] - sums[p][1], gap[p])]
        out.append("| (not explained by one switch) | " + " | ".join(rest) + " |\n\n")
    return "".join(out)


def _share(delta: float, gap: float) -> str:
    """``delta`` in metres and as a percentage of ``gap``."""
    if not math.isfinite(delta):
        return ""
    pct = f" ({100.0 * delta / gap:+.0f}%)" if math.isfinite(gap) and abs(gap) > 1e-9 else ""
    return f"{delta:+.1f}{pct}"


def _claims(v: object) -> str:
    """PASS / FAIL, or "not run" when the row lacks one of the three planners."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "not run"
    return "PASS" if v else "FAIL"


def _cell(r: pd.Series) -> str:
    if not r["n"]:
        return "not run"
    mark = f" †{r['unfinished']}" if r["unfinished"] else ""
    std = f" ({_fmt(r['std_m'])})" if math.isfinite(r["std_m"]) else ""  # none from 1 start
    return f"{_fmt(r['mean_m'])}{std}{mark}"


def _delta(r: pd.Series) -> str:
    if not r["departs_from"] or not math.isfinite(r["delta_m"]):
        return ""
    star = "" if r["paired"] else " (unpaired)"
    if r["n"] < 2:  # one start: a difference, no interval
        return f"{_fmt(r['delta_m'])}{star}"
    few = f" {FEW_STARTS}" if r["n"] < MIN_INTERVAL_STARTS else ""
    return f"{_fmt(r['delta_m'])} [{_fmt(r['ci_low_m'])}, {_fmt(r['ci_high_m'])}]{few}{star}"


def ablation_figure(table: pd.DataFrame, out: str | Path) -> None:
    """One dot (with its 95% interval) per switch and planner: Δ d_T against the base row.

    Left: the paper protocol with one switch on; right: the public protocol with one off.
    Both panels share one distance scale, so that a switch's effect reads the same on
    either side. Writes ``out`` and the same figure as PDF beside it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), sharex=True, sharey=True)
    for ax, base in zip(axes, ("paper", "public"), strict=True):
        sub = table[(table["departs_from"] == base) & (table["switch"] != "")]
        for i, key in enumerate(KEYS):
            for j, p in enumerate(PLANNERS):
                r = sub[(sub["switch"] == key) & (sub["planner"] == p)]
                if r.empty or not math.isfinite(r.iloc[0]["delta_m"]):
                    continue
                r0 = r.iloc[0]
                y = i + (j - 1) * 0.22
                err = [[r0["delta_m"] - r0["ci_low_m"]], [r0["ci_high_m"] - r0["delta_m"]]]
                ax.errorbar(
                    r0["delta_m"],
                    y,
                    xerr=err,
                    fmt="o",
                    color=get_planner(p).colour,
                    ms=4,
                    capsize=2,
                    label=get_planner(p).label if i == 0 else None,
                )
        ax.axvline(0.0, color="0.6", lw=0.8)
        sign = "+" if base == "paper" else "−"
        ax.set_title(f"{base} protocol {sign} one switch")
        ax.set_xlabel(f"Δ d_T against the {base} protocol (m)")
        ax.grid(axis="x", alpha=0.3)
        ax.xaxis.set_tick_params(labelbottom=True)
    axes[0].set_yticks(range(len(KEYS)), [BY_KEY[k].label for k in KEYS], fontsize=8)
    axes[0].invert_yaxis()
    axes[0].legend(loc="best", fontsize=8)
    env = ", ".join(sorted(set(table["env"])))
    n = int(table["n"].max()) if len(table) else 0
    fig.suptitle(
        f"Protocol ablation ({env}, {n} start{'s' if n != 1 else ''} a run): effect of each "
        f"switch on d_T{_interval_words(n)}"
    )
    fig.tight_layout()
    out = Path(out)
    from darepro.outputs import figure_bytes, write_files

    write_files(
        [
            (out, figure_bytes(fig, out, dpi=150)),
            (out.with_suffix(".pdf"), figure_bytes(fig, out.with_suffix(".pdf"))),
        ]
    )
    plt.close(fig)


def _interval_words(n: int) -> str:
    """Return what the figure's error bars are, for its title (none from one start)."""
    if n < 2:
        return ""
    if n < MIN_INTERVAL_STARTS:
        return f", bootstrap intervals from fewer than {MIN_INTERVAL_STARTS} starts (not 95%)"
    return ", 95% intervals"


def report_section(table: pd.DataFrame, figure: str) -> str:
    """Return the ablation's Markdown section (``results/ABLATION.md``)."""
    lines = ["## Protocol ablation: the paper's protocol against the authors' public code's\n"]
    lines.append(
        "\nEach row is a protocol: `paper`, `public` (protocols/public_code.yaml) and each "
        "single switch on (`paper+S`) or off (`public-S`). Δ: the row's d_T minus the d_T of "
        "the protocol it departs from, per start (95% bootstrap interval). *DA < NF < IG*: "
        "the paper's ordering of the means, checked under every row.\n\n"
    )
    for env, g in table.groupby("env", sort=False):
        lines.append(f"### {env}\n\n")
        lines.append(table_markdown(g))
        judged = g[g["claims"].map(lambda v: isinstance(v, bool))]
        fails = sorted(set(judged.loc[~judged["claims"].astype(bool), "row"]))
        unrun = len(set(g["row"])) - len(set(judged["row"]))
        lines.append(
            f"\nClaims DA < NF < IG: {len(set(judged['row'])) - len(fails)} of "
            f"{len(set(judged['row']))} rows pass{'; fail: ' + ', '.join(fails) if fails else ''}"
            f"{f'; {unrun} rows lack a planner (not run)' if unrun else ''}.\n"
        )
        nf = g[(g["planner"] == NF) & (g["departs_from"] == "paper") & (g["switch"] != "")]
        nf = nf[np.isfinite(nf["delta_m"].astype(float))]
        if not nf.empty:
            top = nf.loc[nf["delta_m"].abs().idxmax()]
            lines.append(
                f"\nThe single switch that moves NF's d_T the most from the paper protocol: "
                f"**{top['switch']}** ({BY_KEY[top['switch']].label}), "
                f"{top['delta_m']:+.1f} m.\n\n"
            )
    lines.append(
        "\n### How much of the gap each switch carries\n\n"
        "Per planner, the gap is the public protocol's mean d_T minus the paper protocol's; "
        "each switch's part of it, in metres and as a share of the gap, switched on alone "
        "(`paper+S` minus `paper`) and switched on last (`public` minus `public-S`). Where "
        "the rules did not interact, both would agree and add up to the gap.\n\n"
    )
    lines.append(gap_markdown(table))
    lines.append(f"![protocol ablation]({figure})\n")
    return "".join(lines)
