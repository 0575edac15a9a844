"""The rules of the two simulation protocols, declared once: names, keys, variants, switches.

A *rule* is one choice the simulator makes in one of two ways, the paper protocol's
(darepro's defaults) or the authors' public code's (``protocols/public_code.yaml``). Each
:class:`RuleInfo` names the configuration keys that select its variant; the values of both
variants come from the keys' own field metadata (:func:`darepro.config.spec`: the default
is the paper's, ``public`` the public code's). A *switch* of the ablation
(:mod:`darepro.analysis.ablation`) turns one or more rules from one variant to the other.
Everything that lists rules or switches (the ablation's rows and labels, the protocols
page's table, the configuration reference, ``darepro episode --help``) derives it from
here; the strategy objects of each variant are built by :func:`darepro.sim.rules.build_rules`.

This module imports no NumPy: the command line, the documentation and the workflow read it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from darepro.config import config_field, field_default


@dataclass(frozen=True)
class RuleInfo:
    """One rule of the simulation protocol.

    Attributes
    ----------
    name : str
        Short name (``"frontiers"``), as the configuration's field metadata names it.
    title : str
        What the rule decides, one line.
    keys : tuple of str
        Dotted configuration keys that select its variant.
    public_code : str
        What the public code's variant does (the protocols page's table).
    module : str
        Where the kernels of its variants live.
    switch : str or None
        The ablation switch that turns it (None: no switch of its own).
    planner_params : mapping of str to (paper, public)
        Parameters of the planners that read the rule, set with it by its switch (IG's
        lambda and gain estimator), for a planner that has them.
    follows : tuple of str
        Switches whose rules all take the public variant exactly when this rule does: its
        public variant needs theirs (the unobservable guard), so the ablation sets it with
        them instead of switching it on its own.
    planner_specific : bool
        Only planners that declare it (:attr:`~darepro.sim.planners.PlannerSpec.rules`)
        read it; its switch cannot change another planner's episodes.

    """

    name: str
    title: str
    keys: tuple[str, ...]
    public_code: str
    module: str
    switch: str | None = None
    planner_params: Mapping[str, tuple[Any, Any]] = field(default_factory=dict)
    follows: tuple[str, ...] = ()
    planner_specific: bool = False

    def paper(self) -> dict[str, Any]:
        """Return the paper protocol's value of each key (its default)."""
        return {k: field_default(config_field(k)) for k in self.keys}

    def public(self) -> dict[str, Any]:
        """Return the public code's value of each key."""
        out = {}
        for k in self.keys:
            f = config_field(k)
            out[k] = f.metadata.get("public", field_default(f))
        return out


@dataclass(frozen=True)
class Requirement:
    """A value of one key that works only with given values of others.

    Attributes
    ----------
    key, value : str, object
        The key and the value that needs the others.
    needs : mapping of str to object
        The keys it needs and their values.
    why : str
        Why, in a few words (for the error).

    """

    key: str
    value: Any
    needs: Mapping[str, Any]
    why: str


@dataclass(frozen=True)
class Switch:
    """One row pair of the ablation: the rules it turns, and its label in tables and figures."""

    name: str
    label: str
    rules: tuple[str, ...]


RULES: tuple[RuleInfo, ...] = (
    RuleInfo(
        "rays",
        "the lidar's rays: how many, and at which angles",
        ("sensor.n_rays", "sensor.angles"),
        "360 rays at the angles of `numpy.linspace(-pi, pi, 360, endpoint=False)`, the same in "
        "every episode; range 4.5 m = 18 cells",
        "darepro.sim.rays",
        switch="rays",
    ),
    RuleInfo(
        "mapping",
        "how a scan is written into the robot's map",
        ("protocol.mapping",),
        "thin rays cast in cell units against the walls (both end points strictly on either "
        "side of the ray, not nearly level, the crossing beyond 1e-5 cells); every cell a ray "
        "passes through is *seen free*, the cell of a hit's end point *seen occupied*; then its "
        "rule twice, the scan alone and merged into the map: occupied wins, and a cell becomes "
        "free only if no cell of its 4-neighbourhood stays purely unknown. The start cell is "
        "observed like any other",
        "darepro.sim.ray_mapping",
        switch="mapping",
    ),
    RuleInfo(
        "walls",
        "the ground-truth raster and its grid frame",
        ("protocol.walls", "grid.margin_m"),
        "its frame (origin at the walls' minimum less 10 m, not snapped; extent rounded up to "
        "whole cells), cell centres at integers after the half-cell shift, each wall drawn as "
        "the line of cells it passes through (stepping grid line to grid line with an overshoot "
        "of 1e-9 cell, so through a grid corner it steps diagonally), zero-length segments a "
        "cell each; free space labelled 4-connected, the component of the grid's first cell the "
        "outside, the largest other one the interior, every other free cell *sealed*: unknown "
        "to the predictor",
        "darepro.world.lines",
        switch="walls",
    ),
    RuleInfo(
        "search",
        "the robot's searches: their steps and how they break ties",
        ("protocol.connectivity", "protocol.ties"),
        "breadth-first search with unit steps (rings of growing 4-neighbour distance); a path "
        "steps back to the parent of largest `(col, row)`; goals of equal score go to the "
        "nearest, then the first in `(col, row)` order",
        "darepro.sim.breadth_first",
        switch="motion",
    ),
    RuleInfo(
        "motion",
        "how the robot follows a path, where it plans from and when it replans",
        ("protocol.motion", "protocol.waypoint_spacing_cells"),
        "it plans from the nearest known free cell in sight (within 5 cells along each axis), "
        "drives straight to the last path cell found in sight by bisection over the path, then "
        "along the path; every leg is cut by `numpy.linspace` into waypoints at most 1.5 cells "
        "apart (a corner shared by two legs is a waypoint twice); it scans at each and replans "
        "at the first scan that changes any cell",
        "darepro.sim.motion",
        switch="motion",
    ),
    RuleInfo(
        "paths",
        "the cells every planner's paths may use",
        ("protocol.path_map",),
        "every planner's paths run through known and predicted free cells",
        "darepro.sim.predictions",
        switch="paths",
    ),
    RuleInfo(
        "extent",
        "the cells the oracle predicts",
        ("protocol.prediction_extent",),
        "every unknown cell is predicted",
        "darepro.sim.predictions",
        switch="extent",
    ),
    RuleInfo(
        "frontiers",
        "which cells are frontiers, and what becomes of those the robot cannot reach",
        (
            "protocol.frontiers",
            "protocol.unreachable_frontiers",
            "protocol.frontier_min_distance_cells",
        ),
        "free cells 4-adjacent to unknown, the robot's own cell taken out, then thinned on a "
        "checkerboard exactly as its eight slice assignments thin them (a cell on a white "
        "square goes when a neighbour it is compared with is a frontier; on a grid of odd side "
        "the last white cell of a line is not compared with the one before it); frontiers its "
        "search cannot reach are turned unknown at each plan, twice before every 100th plan "
        "(its main loop plans once more there, for a progress report)",
        "darepro.sim.frontiers",
        switch="frontiers",
    ),
    RuleInfo(
        "candidates",
        "the goals DA, IG, IG-sqrt and TSP score",
        ("protocol.candidates",),
        "DA and IG score the 500 nearest frontiers by path, those within 60 cells of path and "
        "one more; DA's R is every known or predicted free cell of the 121-cell window the "
        "robot can reach by any path, and its distances run over the whole grid; distances "
        "counted from 1 at the source, as it counts them",
        "darepro.sim.planners.nearest_candidates",
        switch="candidates",
        planner_specific=True,
    ),
    RuleInfo(
        "ig",
        "IG's score and where its gain is measured",
        ("protocol.ig_score", "protocol.ig_gain_at"),
        "IG's utility `(lambda / s * ln(1 + G) - D) * s` with `G` the cells one true scan at "
        "the goal would change",
        "darepro.sim.planners.information_gain",
        switch="ig",
        planner_params={
            "planner.params.lambda_m": (4.0, 0.75),
            "planner.params.gain": ("naive", "true"),
        },
        planner_specific=True,
    ),
    RuleInfo(
        "starts",
        "the start locations",
        ("protocol.starts", "protocol.starts_seed"),
        "`numpy.random.default_rng(42).permutation` of the interior cells in its order "
        "(column-major here)",
        "darepro.world.starts",
        switch="starts",
    ),
    RuleInfo(
        "unobservable",
        "darepro's guard: unknown cells next to the robot after a scan stop making frontiers",
        ("protocol.unobservable",),
        "no such guard (it needs none with both its mapping and its frontier rule)",
        "darepro.sim.frontiers",
        follows=("mapping", "frontiers"),
    ),
)
"""Every rule, in the order of the protocols page."""

SWITCHES: tuple[Switch, ...] = (
    Switch("rays", "360 rays at fixed angles instead of 720 seeded", ("rays",)),
    Switch("mapping", "ray-traversal mapping", ("mapping",)),
    Switch("walls", "its frame and walls as lines of cells", ("walls",)),
    Switch("motion", "4-connected BFS, its ties, line of sight", ("search", "motion")),
    Switch("paths", "paths through the predicted map", ("paths",)),
    Switch("extent", "every unknown cell predicted", ("extent",)),
    Switch(
        "frontiers", "4-adjacent decimated frontiers, unreachable ones forgotten", ("frontiers",)
    ),
    Switch("candidates", "DA, IG: the 500 nearest frontiers, R by any path", ("candidates",)),
    Switch("ig", "IG: lambda ln(1+G) at the goal, true gain, lambda 0.75 m", ("ig",)),
    Switch("starts", "its seed-42 starts", ("starts",)),
)
"""The ablation's switches, in its order: each turns the rules it names, together."""

REQUIREMENTS: tuple[Requirement, ...] = (
    Requirement(
        "protocol.ties",
        "public",
        {"protocol.connectivity": 4},
        "the public code's breadth-first search takes 4-connected steps",
    ),
    Requirement(
        "protocol.unobservable",
        "never",
        {"protocol.mapping": "ray_traversal", "protocol.frontiers": "adjacent4_decimated"},
        "without darepro's guard, either rule alone with darepro's other can leave a frontier "
        "for ever (docs, Protocols)",
    ),
)
"""Combinations of values that cannot work unless the keys they need have the given values;
:func:`darepro.sim.rules.build_rules` refuses the others."""


def rule_named(name: str) -> RuleInfo:
    """Return the rule called ``name``."""
    for r in RULES:
        if r.name == name:
            return r
    raise KeyError(name)


def rules_of_switch(switch: Switch) -> tuple[RuleInfo, ...]:
    """Return the rules a switch turns."""
    return tuple(rule_named(n) for n in switch.rules)


def switch_named(name: str) -> Switch:
    """Return the switch called ``name``."""
    for s in SWITCHES:
        if s.name == name:
            return s
    raise KeyError(name)


def rule_of_key(key: str) -> str:
    """Return the name of the rule a dotted configuration key belongs to ("" for none)."""
    return str(config_field(key).metadata.get("rule", ""))


def follower_settings(on: frozenset[str]) -> dict[str, Any]:
    """Values of the rules that follow switches (:attr:`RuleInfo.follows`) for switches ``on``."""
    out: dict[str, Any] = {}
    for r in RULES:
        if r.follows:
            out.update(r.public() if set(r.follows) <= on else r.paper())
    return out


def switch_table() -> str:
    """Return the protocols page's table of the switches, as Markdown (from :data:`RULES`).

    A rule's keys whose values the two protocols share (``waypoint_spacing_cells``,
    ``frontier_min_distance_cells``) are left out.
    """
    lines = [
        "| switch | rule | keys: paper -> public code | the public code's rule (module) |",
        "|---|---|---|---|",
    ]
    for s in SWITCHES:
        for r in rules_of_switch(s):
            paper, public = r.paper(), r.public()
            keys = [
                f"`{k}` {_md(paper[k])} -> {_md(public[k])}"
                for k in r.keys
                if paper[k] != public[k]
            ]
            keys += [
                f"`{k}` {_md(a)} -> {_md(b)} (of a planner that has it)"
                for k, (a, b) in r.planner_params.items()
            ]
            lines.append(
                f"| `{s.name}` | {r.name}: {r.title} | {', '.join(keys)} "
                f"| {r.public_code} (`{r.module}`) |"
            )
    return "\n".join(lines)


def rules_table() -> str:
    """Every rule, its keys and the switch that turns it, as Markdown (configuration reference)."""
    lines = ["| rule | what it decides | keys | switch |", "|---|---|---|---|"]
    for r in RULES:
        switch = f"`{r.switch}`" if r.switch else f"follows {', '.join(r.follows)}"
        keys = ", ".join(f"`{k}`" for k in r.keys)
        lines.append(f"| `{r.name}` | {r.title} | {keys} | {switch} |")
    return "\n".join(lines)


def _md(value: Any) -> str:
    return f"`{value}`"


__all__ = [
    "REQUIREMENTS",
    "RULES",
    "SWITCHES",
    "Requirement",
    "RuleInfo",
    "Switch",
    "follower_settings",
    "rule_named",
    "rule_of_key",
    "rules_of_switch",
    "rules_table",
    "switch_named",
    "switch_table",
]
