"""The rules of one episode, built once from its configuration.

:func:`build_rules` is the only code outside :mod:`darepro.config` that reads the
configuration's protocol section (and ``sensor.angles``): everything else receives the
rule objects it makes (``tests/test_layout.py`` counts the reads). It refuses the
combinations of rules that cannot work (:data:`~darepro.sim.rules.registry.REQUIREMENTS`)
with one error naming both keys and their rules.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from darepro.config import EpisodeConfig, ProtocolConfig, config_field
from darepro.errors import ConfigError
from darepro.sim.rules.driving import (
    CellMotion,
    LineOfSightMotion,
    MotionRule,
    PublicBreadthFirst,
    SearchRule,
    WallPenaltySearch,
)
from darepro.sim.rules.environment import (
    FarthestPointStarts,
    PublicStarts,
    StartsRule,
    UniformStarts,
    WallsRule,
)
from darepro.sim.rules.planning import (
    CandidatesRule,
    ExtentRule,
    FrontierRule,
    IgRule,
    KnownPaths,
    NearestCandidates,
    PathMapRule,
    PredictedPaths,
    WholeGridExtent,
    WindowCandidates,
    WindowExtent,
)
from darepro.sim.rules.registry import REQUIREMENTS, rule_named
from darepro.sim.rules.sensing import (
    CertifiedMapping,
    FixedAngles,
    MappingRule,
    RaysRule,
    RayTraversalMapping,
    SeededAngles,
    UnobservableRule,
)


@dataclass(frozen=True, eq=False)
class PlanningRules:
    """The rules a planner sees (a planning context's ``rules``)."""

    search: SearchRule
    paths: PathMapRule
    frontiers: FrontierRule
    extent: ExtentRule
    candidates: CandidatesRule
    ig: IgRule


@dataclass(frozen=True, eq=False)
class Rules:
    """Every rule of one episode (docs, "Protocols and the ablation").

    Attributes
    ----------
    rays, mapping, unobservable : the sensing rules (:mod:`~darepro.sim.rules.sensing`)
    walls, starts : the environment's (:mod:`~darepro.sim.rules.environment`)
    search, motion : the driving rules (:mod:`~darepro.sim.rules.driving`)
    planning : PlanningRules
        The frontier, path-map, extent, candidates and IG rules
        (:mod:`~darepro.sim.rules.planning`).

    """

    rays: RaysRule
    mapping: MappingRule
    unobservable: UnobservableRule
    walls: WallsRule
    starts: StartsRule
    search: SearchRule
    motion: MotionRule
    planning: PlanningRules

    @property
    def needs_ray_sensor(self) -> bool:
        """Whether the episode builds the thin-ray lidar (its scans, or its line of sight)."""
        return self.mapping.casts_rays or self.motion.needs_sight


def build_rules(config: EpisodeConfig) -> Rules:
    """Return the rules of an episode under ``config``.

    Raises
    ------
    ConfigError
        For a combination of values that cannot work (naming both keys and their rules).

    """
    check_requirements(config)
    p = config.protocol
    sensor = config.sensor
    rays: RaysRule = (FixedAngles if sensor.angles == "fixed" else SeededAngles)(sensor.n_rays)
    mapping: MappingRule = (
        RayTraversalMapping() if p.mapping == "ray_traversal" else CertifiedMapping()
    )
    search: SearchRule = (
        PublicBreadthFirst() if p.ties == "public" else WallPenaltySearch(p.connectivity)
    )
    motion: MotionRule = (
        LineOfSightMotion(p.waypoint_spacing_cells) if p.motion == "line_of_sight" else CellMotion()
    )
    starts: StartsRule
    if p.starts == "uniform":
        starts = UniformStarts(p.starts_seed)
    elif p.starts == "public":
        starts = PublicStarts(p.starts_seed)
    else:
        starts = FarthestPointStarts()
    planning = PlanningRules(
        search=search,
        paths=PredictedPaths() if p.path_map == "predicted" else KnownPaths(),
        frontiers=FrontierRule(
            p.frontiers,
            forget=p.unreachable_frontiers == "forget",
            min_distance_cells=p.frontier_min_distance_cells,
            connectivity=search.connectivity,
        ),
        extent=WholeGridExtent() if p.prediction_extent == "all" else WindowExtent(),
        candidates=NearestCandidates() if p.candidates == "nearest" else WindowCandidates(),
        ig=IgRule(
            p.ig_score,
            at_goal=p.ig_gain_at == "goal",
            counts_changes=p.ig_gain_at == "goal" and mapping.casts_rays,
        ),
    )
    return Rules(
        rays=rays,
        mapping=mapping,
        unobservable=UnobservableRule(p.unobservable == "mark"),
        walls=WallsRule(p.walls, config),
        starts=starts,
        search=search,
        motion=motion,
        planning=planning,
    )


def motion_of_document(config: Mapping[str, Any]) -> MotionRule:
    """Return the motion rule of a result document's configuration (plain data).

    ``config`` is the ``config`` section of a ``result.json`` (what
    :func:`~darepro.config.to_mapping` wrote); a missing protocol section or key takes its
    default, as an older document's would.

    Raises
    ------
    ConfigError
        For a waypoint spacing that is not a positive finite number.

    """
    raw = config.get("protocol")
    section: Mapping[str, Any] = raw if isinstance(raw, Mapping) else {}
    default = ProtocolConfig()
    if section.get("motion", default.motion) != "line_of_sight":
        return CellMotion()
    spacing = section.get("waypoint_spacing_cells", default.waypoint_spacing_cells)
    if (
        isinstance(spacing, bool)
        or not isinstance(spacing, int | float)
        or not 0 < spacing < math.inf
    ):
        raise ConfigError(
            f"config.protocol.waypoint_spacing_cells = {spacing!r}; expected a number > 0"
        )
    return LineOfSightMotion(float(spacing))


def check_requirements(config: EpisodeConfig) -> None:
    """Refuse a combination of rules that cannot work (:data:`REQUIREMENTS`).

    Raises
    ------
    ConfigError
        ``config.protocol.ties: 'public' (rule search) works only with
        protocol.connectivity 4 (rule search): ...; expected connectivity 4, got 8``.

    """
    for req in REQUIREMENTS:
        if value_at(config, req.key) != req.value:
            continue
        wrong = {k: value_at(config, k) for k, v in req.needs.items() if value_at(config, k) != v}
        if wrong:
            needs = " and ".join(f"{k} {v!r} ({_rule(k)})" for k, v in req.needs.items())
            got = " and ".join(str(v) for v in wrong.values())
            expected = " and ".join(f"{k.rsplit('.', 1)[-1]} {req.needs[k]}" for k in wrong)
            raise ConfigError(
                f"config.{req.key}: {req.value!r} ({_rule(req.key)}) works only with {needs}: "
                f"{req.why}; expected {expected}, got {got}"
            )


def value_at(config: EpisodeConfig, key: str) -> Any:
    """Return the value of a dotted configuration key (``"protocol.ties"``)."""
    node: Any = config
    for part in key.split("."):
        node = getattr(node, part)
    return node


def _rule(key: str) -> str:
    rule = config_field(key).metadata.get("rule", "")
    switch = rule_named(rule).switch if rule else None
    return f"rule {rule}, switch {switch}" if switch else f"rule {rule}"
