"""Planners as small strategies, chosen by name from a registry.

Adding a planner takes one function::

    from darepro.sim.planners import register_planner

    @register_planner("farthest")
    def farthest_frontier(ctx):
        \"\"\"Go to the farthest reachable frontier.\"\"\"
        res = ctx.search_from_robot()
        if len(res.targets_found) == 0:
            return None
        goal = res.targets_found[-1]
        return ctx.decision_to(res, goal, score=float(res.length(goal)))

A planner with parameters also names a frozen dataclass; its fields become the
``planner.params`` keys of the config and the function is called as ``plan(ctx, params)``.
Every registered planner is run through the same contract checks in the tests.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from darepro.errors import UnknownNameError
from darepro.sim.planners.base import (
    Decision,
    PlannerContractError,
    PlanningContext,
    check_decision,
)

__all__ = [
    "Decision",
    "PlannerContractError",
    "PlannerSpec",
    "PlanningContext",
    "check_decision",
    "get_planner",
    "planner_names",
    "planner_params_type",
    "register_planner",
]


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planner.

    Parameters
    ----------
    name : str
        Registry name (``"nf"``, ``"da"``, ``"ig"``, ...).
    fn : callable
        ``fn(ctx)`` or ``fn(ctx, params)`` returning a :class:`Decision` or None.
    params_type : type or None
        Frozen dataclass of the planner's parameters.
    summary : str
        First line of the function's docstring.

    """

    name: str
    fn: Callable[..., Decision | None]
    params_type: type | None
    summary: str

    def bind(self, params: Any) -> Callable[[PlanningContext], Decision | None]:
        """Return ``plan(ctx)`` with the parameters bound."""
        if self.params_type is None:
            return self.fn
        if params is None:
            params = self.params_type()
        if not isinstance(params, self.params_type):
            raise TypeError(
                f"planner {self.name!r} expects {self.params_type.__name__}, got {params!r}"
            )
        fn = self.fn

        def plan(ctx: PlanningContext) -> Decision | None:
            return fn(ctx, params)

        return plan


_REGISTRY: dict[str, PlannerSpec] = {}


def register_planner(
    name: str, params: type | None = None
) -> Callable[[Callable[..., Decision | None]], Callable[..., Decision | None]]:
    """Register a planner function under ``name`` (decorator).

    Parameters
    ----------
    name : str
        Registry name; must be new.
    params : type, optional
        Frozen dataclass of the planner's parameters.

    """

    def deco(fn: Callable[..., Decision | None]) -> Callable[..., Decision | None]:
        if name in _REGISTRY and _REGISTRY[name].fn is not fn:
            raise ValueError(f"a planner named {name!r} is already registered")
        n_args = len(inspect.signature(fn).parameters)
        expected = 1 if params is None else 2
        if n_args != expected:
            raise TypeError(
                f"planner {name!r}: expected a function of {expected} argument(s) "
                f"({'ctx' if params is None else 'ctx, params'}), got {n_args}"
            )
        doc = inspect.getdoc(fn) or ""
        _REGISTRY[name] = PlannerSpec(name, fn, params, doc.splitlines()[0] if doc else "")
        return fn

    return deco


def get_planner(name: str) -> PlannerSpec:
    """Return the registered planner ``name``; an unknown name lists the valid ones."""
    _load_builtin()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownNameError("planner", name, _REGISTRY) from None


def planner_params_type(name: str) -> type | None:
    """Return the parameter dataclass of planner ``name`` (None if it has none)."""
    return get_planner(name).params_type


def planner_names() -> list[str]:
    """Return the names of all registered planners, sorted."""
    _load_builtin()
    return sorted(_REGISTRY)


def _load_builtin() -> None:
    # The built-in planners register themselves on import.
    from darepro.sim.planners import distance_advantage, information_gain, nearest  # noqa: F401
