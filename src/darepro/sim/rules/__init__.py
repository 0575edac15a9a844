"""The rules of the simulation protocols: each one a strategy, chosen once per episode.

darepro runs two protocols, the paper's (the defaults) and the authors' public code's
(``protocols/public_code.yaml``), and an ablation between them that swaps one rule at a
time. A *rule* is one choice the simulator makes one way or the other: the lidar's rays,
the mapping, the walls and grid frame, the frontiers (and unreachable ones), the robot's
searches, its motion, the cells paths use, the prediction extent, the candidates, IG's
score and gain site, the start locations, and darepro's unobservable guard.

* :mod:`~darepro.sim.rules.registry`: every rule and ablation switch declared once (names,
  keys, descriptions, which combinations need which); imports no NumPy.
* :func:`~darepro.sim.rules.build.build_rules`: the only reader of the configuration's
  protocol section; returns a :class:`~darepro.sim.rules.build.Rules` of strategy objects
  (:mod:`~darepro.sim.rules.sensing`, :mod:`~darepro.sim.rules.environment`,
  :mod:`~darepro.sim.rules.driving`, :mod:`~darepro.sim.rules.planning`), which the episode
  loop, world loading, start selection and planners receive.

The strategy modules import the simulator's kernels; this package's ``__init__`` imports
only the registry.
"""

from typing import TYPE_CHECKING, Any

from darepro.sim.rules.registry import (
    REQUIREMENTS,
    RULES,
    SWITCHES,
    Requirement,
    RuleInfo,
    Switch,
    rule_named,
    switch_named,
)

if TYPE_CHECKING:
    from darepro.sim.rules.build import PlanningRules, Rules, build_rules

_FROM_BUILD = frozenset({"PlanningRules", "Rules", "build_rules"})


def __getattr__(name: str) -> Any:
    # The strategy objects (and the kernels they use) are imported when first asked for.
    if name in _FROM_BUILD:
        from darepro.sim.rules import build

        return getattr(build, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "REQUIREMENTS",
    "RULES",
    "SWITCHES",
    "PlanningRules",
    "Requirement",
    "RuleInfo",
    "Rules",
    "Switch",
    "build_rules",
    "rule_named",
    "switch_named",
]
