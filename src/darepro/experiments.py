"""The paper's experiments as sets of canonical episodes (used by the Snakemake workflow).

An episode is identified by :class:`EpisodeKey`: the true environment, where predictions
come from, the planner and its settings, and the start location. Keys are canonical, so an
episode that several experiments need runs once. What makes a key canonical is declared by
each planner's :class:`~darepro.sim.planners.PlannerSpec`, never here:

* a planner that ignores predictions (``uses_predictions``; nearest frontier, IG with the
  true-gain estimator) has prediction ``same`` and no ``c_p`` in its variant;
* parameter settings that *are* another planner (``collapse``; IG with ``lambda = 0`` is
  nearest frontier) map to that planner's key;
* the variant names the settings (``path_params``, then ``cp{c_p}``; ``base`` when empty).

Results path (relative to the results directory)::

    episodes/{truth}/{prediction}/{planner}/{variant}/s{start}/result.json   (+ recording.rrd)

``truth`` is a map name of the config (``office``) or ``{name}_cluttered`` (one cluttered
map per start location); ``prediction`` is ``same``, ``clean`` (the clean map) or
``cluttered`` (an independently cluttered map, one per start location); ``variant`` is, for
the built-in planners, ``base`` (nf), ``cp{c}`` (da, tsp), ``naive_lam{l}_cp{c}`` or
``true_lam{l}`` (ig, igsqrt), with numbers written by :func:`fmt` (``inf``, ``-4``, ``0.5``).

The experiments themselves (which planners Table I, the figures and the baselines table
compare) are the paper's and the workflow config's: :data:`PAPER_METHODS` names the paper's
three, the ``baselines`` section of the config lists the others.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from darepro.errors import ConfigError, UnknownNameError
from darepro.sim.planners import fmt, get_planner

EXPERIMENTS = ("table1", "fig1", "fig4", "fig5", "table2", "baselines")
CLUTTERED = "_cluttered"


PREDICTIONS = ("same", "clean", "cluttered")
"""Where an episode's predictions come from (see the module docstring)."""

NF, DA, IG = "nf", "da", "ig"
"""The paper's methods (Table I, Figs. 1, 4, 5, Table II): nearest frontier, the reference
of every paired comparison, distance advantage and information gain. The one place outside
the planners' own modules where their names are written: the analysis, the ablation, the
claims and the workflow name the paper's methods through these constants, everything else
about a planner through its :class:`~darepro.sim.planners.PlannerSpec`."""
PAPER_METHODS = (NF, DA, IG)
TSP = "tsp"
"""The public code's frontier-tour baseline, which the open question "is DA shorter than
TSP?" compares with DA (``darepro.analysis.claims``)."""


def _num(text: str) -> float:
    return math.inf if text == "inf" else float(text)


def _text(value: Any) -> str:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return fmt(value)
    return str(value)


@dataclass(frozen=True, order=True)
class EpisodeKey:
    """One canonical episode.

    Parameters
    ----------
    truth : str
        Map name, or ``{name}_cluttered``.
    prediction : str
        ``same``, ``clean`` or ``cluttered``.
    planner : str
        Registry name of the planner.
    variant : str
        Planner settings, canonical (see the module docstring).
    start : int
        Start location index.

    """

    truth: str
    prediction: str
    planner: str
    variant: str
    start: int

    @property
    def directory(self) -> str:
        """Directory of the episode's outputs, relative to the results directory."""
        return (
            f"episodes/{self.truth}/{self.prediction}/{self.planner}/{self.variant}/s{self.start}"
        )

    @property
    def env(self) -> str:
        """The clean map the truth is made from."""
        return self.truth.removesuffix(CLUTTERED)

    def settings(self) -> dict[str, str]:
        """Return the ``--set`` assignments of this episode's planner settings."""
        spec = get_planner(self.planner)
        raw, c_p = spec.parse_variant(self.variant)
        out = {f"planner.params.{k}": _text(v) for k, v in raw.items()}
        if spec.predicts(raw):
            out["prediction.c_p_cells"] = fmt(c_p)
        return out


def episode_key(
    truth: str,
    prediction: str,
    planner: str,
    params: Mapping[str, Any] | None,
    c_p: float,
    start: int,
) -> EpisodeKey:
    """Return the canonical key of ``planner`` with ``params`` (plain data) and ``c_p``.

    Raises
    ------
    ConfigError
        For an unknown planner or bad parameters.

    """
    spec = get_planner(planner)
    full = spec.plain_params(params)
    if spec.collapse is not None:
        other = spec.collapse(full)
        if other is not None and other != planner:
            return episode_key(truth, prediction, other, None, c_p, start)
    if not spec.predicts(full):
        prediction = "same"
    return EpisodeKey(truth, prediction, planner, spec.variant(full, c_p), int(start))


def nf_key(truth: str, start: int) -> EpisodeKey:
    """Return the nearest-frontier episode on ``truth`` from ``start``."""
    return episode_key(truth, "same", NF, None, math.inf, start)


def da_key(truth: str, prediction: str, c_p: float, start: int) -> EpisodeKey:
    """Return a distance-advantage episode."""
    return episode_key(truth, prediction, DA, None, c_p, start)


def ig_key(
    truth: str, prediction: str, gain: str, lam: float, c_p: float, start: int
) -> EpisodeKey:
    """Return an information-gain episode, canonical (``lambda = 0`` is nearest frontier)."""
    return episode_key(truth, prediction, IG, {"gain": gain, "lambda_m": lam}, c_p, start)


def parse_key(
    truth: str, prediction: str, planner: str, variant: str, start: str | int
) -> EpisodeKey:
    """Rebuild a key from path parts (Snakemake wildcards), checking it is canonical.

    Raises
    ------
    ConfigError
        Naming the part that is not valid.

    """
    k = EpisodeKey(truth, prediction, planner, variant, int(start))
    if prediction not in PREDICTIONS:
        raise ConfigError(
            f"episode {k.directory}: prediction {prediction!r} is not same, clean or cluttered"
        )
    try:
        spec = get_planner(planner)
    except UnknownNameError as exc:
        raise ConfigError(
            f"episode {k.directory}: {variant!r} is not a variant of planner {planner!r} ({exc})"
        ) from None
    try:
        raw, c_p = spec.parse_variant(variant)
    except ConfigError as exc:
        raise ConfigError(f"episode {k.directory}: {exc}") from None
    canonical = episode_key(truth, prediction, planner, raw, c_p, k.start)
    if canonical != k:
        raise ConfigError(f"episode {k.directory} is not canonical; it is {canonical.directory}")
    return k


@dataclass(frozen=True)
class PlannerEntry:
    """One planner of a workflow config list: a name (or reference) and its parameters."""

    name: str
    params: Mapping[str, Any] | None = None


def planner_entries(value: Any, where: str) -> list[PlannerEntry]:
    """Read a config list of planners.

    Each entry is a name, a ``module:function`` reference or ``{name: ..., params: {...}}``.

    Raises
    ------
    ConfigError
        Naming ``where`` and the bad entry.

    """
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{where}: expected a non-empty list of planners, got {value!r}")
    out = []
    for i, item in enumerate(value):
        if isinstance(item, str):
            out.append(PlannerEntry(item))
        elif (
            isinstance(item, Mapping)
            and isinstance(item.get("name"), str)
            and set(item) <= {"name", "params"}
            and isinstance(item.get("params") or {}, Mapping)
        ):
            out.append(PlannerEntry(item["name"], item.get("params")))
        else:
            raise ConfigError(
                f"{where}[{i}]: {item!r}; expected a planner name or {{name: ..., params: ...}}"
            )
    return out


def _starts(config: Mapping[str, Any]) -> range:
    return range(int(config["starts"]))


def episodes_for(config: Mapping[str, Any], experiment: str) -> list[EpisodeKey]:
    """Return the canonical episodes one experiment needs, sorted, without duplicates.

    Parameters
    ----------
    config : mapping
        The workflow config (``workflow/config.yaml``, validated).
    experiment : str
        One of :data:`EXPERIMENTS`.

    """
    lam = float(config["lambda_default"])
    inf = math.inf
    keys: set[EpisodeKey] = set()
    if experiment == "table1":
        for env in config["table1"]["envs"]:
            for k in _starts(config):
                keys |= {
                    nf_key(env, k),
                    da_key(env, "same", inf, k),
                    ig_key(env, "same", "naive", lam, inf, k),
                }
    elif experiment == "fig4":
        env = config["fig4"]["env"]
        listed = config["fig4"].get("planners")
        for k in _starts(config):
            if listed is None:
                keys |= {
                    nf_key(env, k),
                    da_key(env, "same", inf, k),
                    ig_key(env, "same", "naive", lam, inf, k),
                }
            else:
                for e in planner_entries(listed, "fig4.planners"):
                    keys.add(episode_key(env, "same", e.name, e.params, inf, k))
    elif experiment == "baselines":
        sec = config.get("baselines")
        if sec is not None:
            entries = planner_entries(sec.get("planners"), "baselines.planners")
            for env in sec["envs"]:
                for k in _starts(config):
                    for e in entries:
                        keys.add(episode_key(env, "same", e.name, e.params, inf, k))
    elif experiment == "fig1":
        env = config["fig1"]["env"]
        for k in _starts(config):
            for lam_i in config["fig1"]["lambdas"]:
                keys.add(ig_key(env, "same", "naive", float(lam_i), 0.0, k))
                keys.add(ig_key(env, "same", "true", float(lam_i), inf, k))
            keys.add(nf_key(env, k))
    elif experiment == "fig5":
        env = config["fig5"]["env"]
        for k in _starts(config):
            keys.add(nf_key(env, k))
            for c in config["fig5"]["c_p"]:
                keys.add(da_key(env, "same", _num(str(c)), k))
                keys.add(ig_key(env, "same", "naive", lam, _num(str(c)), k))
    elif experiment == "table2":
        env = config["table2"]["env"]
        cl = env + CLUTTERED
        for k in _starts(config):
            keys |= {
                nf_key(env, k),
                da_key(env, "same", inf, k),
                ig_key(env, "same", "naive", lam, inf, k),
            }
            keys.add(nf_key(cl, k))
            for pred in ("clean", "cluttered"):
                keys.add(da_key(cl, pred, inf, k))
                keys.add(ig_key(cl, pred, "naive", lam, inf, k))
    else:
        raise ConfigError(
            f"unknown experiment {experiment!r}; expected one of {', '.join(EXPERIMENTS)}"
        )
    return sorted(keys)


def all_episodes(
    config: Mapping[str, Any], experiments: Iterable[str] = EXPERIMENTS
) -> list[EpisodeKey]:
    """Return every canonical episode of ``experiments``, each once, sorted."""
    out: set[EpisodeKey] = set()
    for e in experiments:
        out.update(episodes_for(config, e))
    return sorted(out)
