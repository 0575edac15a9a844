"""The paper's experiments as sets of canonical episodes (used by the Snakemake workflow).

An episode is identified by :class:`EpisodeKey`: the true environment, where predictions
come from, the planner and its settings, and the start location. Keys are canonical, so an
episode that several experiments need runs once:

* nearest frontier ignores predictions: its prediction is always ``same`` and it has one
  variant, ``base``;
* information gain with ``lambda = 0`` *is* nearest frontier (the same trajectory), so it
  maps to the nearest-frontier key;
* the true-gain estimator ignores predictions: prediction ``same`` and no ``c_p``.

Results path (relative to the results directory)::

    episodes/{truth}/{prediction}/{planner}/{variant}/s{start}/result.json   (+ recording.rrd)

``truth`` is a map name of the config (``office``) or ``{name}_cluttered`` (one cluttered
map per start location); ``prediction`` is ``same``, ``clean`` (the clean map) or
``cluttered`` (an independently cluttered map, one per start location); ``variant`` is
``base`` (nf), ``cp{c}`` (da), ``naive_lam{l}_cp{c}`` or ``true_lam{l}`` (ig), with numbers
written by :func:`fmt` (``inf``, ``-4``, ``0.5``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from darepro.errors import ConfigError

EXPERIMENTS = ("table1", "fig1", "fig4", "fig5", "table2")
CLUTTERED = "_cluttered"


def fmt(x: float) -> str:
    """Write a number for a path: ``inf``, ``-4``, ``2``, ``0.5`` (shortest exact form).

    >>> [fmt(v) for v in (float("inf"), -4.0, 2, 0.5, 1e-3)]
    ['inf', '-4', '2', '0.5', '0.001']
    """
    v = float(x)
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == int(v):
        return str(int(v))
    return repr(v)


def _num(text: str) -> float:
    return math.inf if text == "inf" else float(text)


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
        ``nf``, ``da`` or ``ig``.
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
        if self.planner == "nf":
            return {}
        if self.planner == "da":
            m = re.fullmatch(r"cp(.+)", self.variant)
            assert m is not None
            return {"prediction.c_p_cells": m.group(1)}
        m = re.fullmatch(r"(naive)_lam(.+)_cp(.+)|(true)_lam(.+)", self.variant)
        assert m is not None
        if m.group(1):
            return {
                "planner.params.gain": "naive",
                "planner.params.lambda_m": m.group(2),
                "prediction.c_p_cells": m.group(3),
            }
        return {"planner.params.gain": "true", "planner.params.lambda_m": m.group(5)}


def nf_key(truth: str, start: int) -> EpisodeKey:
    """Return the nearest-frontier episode on ``truth`` from ``start``."""
    return EpisodeKey(truth, "same", "nf", "base", start)


def da_key(truth: str, prediction: str, c_p: float, start: int) -> EpisodeKey:
    """Return a distance-advantage episode."""
    return EpisodeKey(truth, prediction, "da", f"cp{fmt(c_p)}", start)


def ig_key(
    truth: str, prediction: str, gain: str, lam: float, c_p: float, start: int
) -> EpisodeKey:
    """Return an information-gain episode, canonical (``lambda = 0`` is nearest frontier)."""
    if float(lam) == 0.0:
        return nf_key(truth, start)
    if gain == "true":
        return EpisodeKey(truth, "same", "ig", f"true_lam{fmt(lam)}", start)
    return EpisodeKey(truth, prediction, "ig", f"naive_lam{fmt(lam)}_cp{fmt(c_p)}", start)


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
    if prediction not in ("same", "clean", "cluttered"):
        raise ConfigError(
            f"episode {k.directory}: prediction {prediction!r} is not same, clean or cluttered"
        )
    patterns = {
        "nf": r"base",
        "da": r"cp(inf|-?[0-9.e+-]+)",
        "ig": r"naive_lam-?[0-9.e+-]+_cp(inf|[0-9.e+-]+)|true_lam-?[0-9.e+-]+",
    }
    if planner not in patterns or not re.fullmatch(patterns[planner], variant):
        raise ConfigError(
            f"episode {k.directory}: {variant!r} is not a variant of planner {planner!r}"
        )
    canonical = {
        "nf": lambda: nf_key(truth, k.start),
        "da": lambda: k,
        "ig": lambda: ig_key(truth, prediction, *_ig_parts(variant), k.start),
    }[planner]()
    if planner == "nf" and prediction != "same":
        canonical = nf_key(truth, k.start)
    if canonical != k:
        raise ConfigError(f"episode {k.directory} is not canonical; it is {canonical.directory}")
    return k


def _ig_parts(variant: str) -> tuple[str, float, float]:
    m = re.fullmatch(r"naive_lam(.+)_cp(.+)", variant)
    if m:
        return "naive", _num(m.group(1)), _num(m.group(2))
    m2 = re.fullmatch(r"true_lam(.+)", variant)
    assert m2 is not None
    return "true", _num(m2.group(1)), math.inf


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
    if experiment in ("table1", "fig4"):
        envs = config["table1"]["envs"] if experiment == "table1" else [config["fig4"]["env"]]
        for env in envs:
            for k in _starts(config):
                keys |= {
                    nf_key(env, k),
                    da_key(env, "same", inf, k),
                    ig_key(env, "same", "naive", lam, inf, k),
                }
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
