"""The protocol's rules: one strategy per rule, its variant picked from the configuration.

Each rule of the registry has a paper and a public-code variant; :func:`build_rules` picks
them from the keys the registry names, and an ablation switch turns exactly its rules.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from darepro.config import EpisodeConfig, apply_sets, load_episode_config
from darepro.errors import ConfigError
from darepro.sim.rules import RULES, SWITCHES, build_rules
from darepro.sim.rules.build import Rules

PUBLIC = Path(__file__).resolve().parents[1] / "protocols" / "public_code.yaml"


def variants(r: Rules) -> dict[str, tuple[object, ...]]:
    """Each rule's variant as the names of its strategy objects and their settings."""
    p = r.planning
    return {
        "rays": (r.rays.name, r.rays.n_rays),
        "mapping": (r.mapping.name,),
        "walls": (r.walls.name, r.walls.grid.margin_m),
        "search": (p.search.name, p.search.connectivity),
        "motion": (r.motion.name,),
        "paths": (p.paths.name,),
        "extent": (p.extent.name,),
        "frontiers": (p.frontiers.shape, p.frontiers.forget, p.frontiers.min_distance_cells),
        "candidates": (p.candidates.name,),
        "ig": (p.ig.score, p.ig.at_goal, p.ig.counts_changes),
        "starts": (r.starts.name, getattr(r.starts, "seed", None)),
        "unobservable": (r.unobservable.name,),
    }


def test_every_rule_has_a_paper_and_a_public_variant():
    paper = variants(build_rules(EpisodeConfig()))
    public = variants(build_rules(load_episode_config(PUBLIC)))
    assert set(paper) == {r.name for r in RULES}
    assert paper == {
        "rays": ("seeded", 720),
        "mapping": ("certified",),
        "walls": ("touch", 1.0),
        "search": ("wall_penalty", 8),
        "motion": ("cells",),
        "paths": ("known",),
        "extent": ("window",),
        "frontiers": ("adjacent8", False, 0.0),
        "candidates": ("window",),
        "ig": ("log_max1", False, False),
        "starts": ("farthest_point", None),
        "unobservable": ("mark",),
    }
    assert all(paper[k] != public[k] for k in paper), "a rule the public profile leaves as is"
    assert public["ig"] == ("log1p", True, True)  # the true gain counts the rays' changes


@pytest.mark.parametrize("switch", SWITCHES, ids=[s.name for s in SWITCHES])
def test_a_switch_turns_exactly_its_rules(switch):
    from darepro.analysis.ablation import BY_KEY

    on = apply_sets(EpisodeConfig(), [f"{k}={v!r}" for k, v in BY_KEY[switch.name].public.items()
                                      if not k.startswith("planner.")])  # fmt: skip
    before, after = variants(build_rules(EpisodeConfig())), variants(build_rules(on))
    turned = {k for k in before if before[k] != after[k]}
    assert turned == set(switch.rules)


def test_unreachable_frontiers_are_forgotten_once_a_plan_twice_every_hundredth():
    keep = build_rules(EpisodeConfig()).planning.frontiers
    forget = build_rules(load_episode_config(PUBLIC)).planning.frontiers
    assert [keep.forget_passes(k) for k in (0, 1, 100)] == [0, 0, 0]
    assert [forget.forget_passes(k) for k in (0, 1, 99, 100, 101)] == [2, 1, 1, 2, 1]


def test_the_public_code_s_variants_pick_the_public_implementations():
    from darepro.sim.planners import get_planner

    public = build_rules(load_episode_config(PUBLIC)).planning.candidates
    paper = build_rules(EpisodeConfig()).planning.candidates
    for name in ("da", "ig", "igsqrt", "tsp"):
        spec = get_planner(name)
        assert "candidates" in spec.rules
        assert public.implementation(spec.fn, spec.variants) is spec.variants["nearest"]
        assert paper.implementation(spec.fn, spec.variants) is spec.fn
    nf = get_planner("nf")
    assert public.implementation(nf.fn, nf.variants) is nf.fn and not nf.rules


@pytest.mark.parametrize(
    ("sets", "match"),
    [
        (["protocol.ties='public'"], r"ties.*rule search, switch motion.*connectivity 4, got 8"),
        (
            ["protocol.unobservable='never'", "protocol.mapping='ray_traversal'"],
            r"unobservable.*protocol\.frontiers 'adjacent4_decimated'.*got adjacent8$",
        ),
    ],
)
def test_rules_that_cannot_work_together_are_refused_naming_both(sets, match):
    with pytest.raises(ConfigError, match=match):
        build_rules(apply_sets(EpisodeConfig(), sets))
