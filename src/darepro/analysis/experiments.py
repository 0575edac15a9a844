"""The paper's experiments as selections of rows of an episode table.

:class:`AnalysisConfig` holds what the analysis reads of the workflow config
(``workflow/config.yaml``): the environments of Table I, the environment and grid of each
figure, Table II's environment, the IG gain affinity and the bootstrap settings. Nothing
about an experiment is hard-coded here: a reduced (smoke) config gives reduced tables.

A :class:`Method` is a planner with its settings (gain estimator, lambda, prediction range);
:func:`select` picks its episodes for one (truth, prediction) condition by their fields.
What a method is called and whether it reads predictions come from its planner's
:class:`~darepro.sim.planners.PlannerSpec`; which planners an experiment compares, from
the paper (:data:`darepro.experiments.PAPER_METHODS`) and the workflow config (the
``baselines`` section, ``fig4.planners``).
An episode serves every experiment whose selection it matches: the Table I NF runs in the
office are also Fig. 1's lambda = 0, Fig. 5's NF line and Table II's clean row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import pandas as pd
import yaml

from darepro.analysis.episodes import OWN_COLUMNS
from darepro.config import safe_load_text
from darepro.errors import ConfigError
from darepro.experiments import DA, IG, PlannerEntry, planner_entries
from darepro.experiments import NF as NF_NAME
from darepro.sim.planners import get_planner

SAME = "same"
"""Prediction tag: the oracle predictions come from the true map."""
CLEAN = "clean"
"""Prediction tag: predictions from the clean map, the truth being cluttered."""
CLUTTERED = "cluttered"
"""Prediction tag: predictions from an independently cluttered map."""

T = TypeVar("T")


def cluttered(env: str) -> str:
    """Return the ``truth`` tag of the cluttered version of ``env`` (``office_cluttered``)."""
    return f"{env}_cluttered"


@dataclass(frozen=True)
class Method:
    """A planner with its settings, as the fields of an episode table.

    Parameters
    ----------
    planner : str
        Registry name of the planner.
    gain : str
        Gain estimator (``naive`` or ``true``) of a planner with a ``gain`` parameter;
        ``""`` for other planners.
    lambda_m : float
        Gain affinity of a planner with a ``lambda_m`` parameter, metres; NaN for others.
    c_p : float
        Prediction range, cells (``inf``: unlimited); NaN for planners without predictions.
    params : str
        The planner's other parameters that name its variant, as the episode table's
        ``params`` column writes them (``elkai``); ``""`` for the paper's planners. The
        label shows them where they are not the planner's defaults.

    Examples
    --------
    >>> Method("ig", "naive", 4.0, math.inf).label
    'IG (naive, λ=4, c_p=inf)'
    >>> Method("nf").uses_predictions
    False

    """

    planner: str
    gain: str = ""
    lambda_m: float = math.nan
    c_p: float = math.nan
    params: str = ""

    @property
    def uses_predictions(self) -> bool:
        """Whether the planner reads predictions with these settings (its spec says)."""
        return get_planner(self.planner).predicts({"gain": self.gain} if self.gain else None)

    @property
    def label(self) -> str:
        """A short human-readable name."""
        spec = get_planner(self.planner)
        parts = []
        if self.params and self.params != spec.variant_params(None, exclude=OWN_COLUMNS):
            parts.append(self.params)  # settings other than the defaults
        if self.gain:
            parts.append(self.gain)
        if not math.isnan(self.lambda_m):
            parts.append(f"λ={self.lambda_m:g}")
        if not math.isnan(self.c_p):
            parts.append(f"c_p={self.c_p:g}")
        name = spec.label
        return f"{name} ({', '.join(parts)})" if parts else name

    def mask(self, frame: pd.DataFrame) -> pd.Series:
        """Return the rows of ``frame`` run with this planner and these settings."""
        m = frame["planner"] == self.planner
        m &= frame["gain"] == self.gain
        m &= _same(frame["lambda_m"], self.lambda_m)
        m &= _same(frame["c_p"], self.c_p)
        if "params" in frame.columns:
            m &= frame["params"] == self.params
        elif self.params:
            m &= False
        return m


NF = Method(NF_NAME)
"""Nearest frontier, the reference of every paired comparison."""


def method_of(entry: PlannerEntry, c_p: float = math.inf) -> Method:
    """Return the method a config's planner entry runs as (collapsed as its spec says).

    >>> method_of(PlannerEntry("ig", {"lambda_m": 0.0})).label
    'NF'
    """
    spec = get_planner(entry.name)
    full = spec.plain_params(entry.params)
    other = spec.collapse(full) if spec.collapse is not None else None
    if other is not None and other != entry.name:
        return method_of(PlannerEntry(other), c_p)
    return Method(
        spec.name,
        str(full.get("gain", "")),
        float(full.get("lambda_m", math.nan)),
        c_p if spec.predicts(full) else math.nan,
        spec.variant_params(full, exclude=OWN_COLUMNS),
    )


def _same(col: pd.Series, value: float) -> pd.Series:
    return col.isna() if math.isnan(value) else col == value


def select(frame: pd.DataFrame, truth: str, prediction: str, method: Method) -> pd.DataFrame:
    """Return the episodes of ``method`` on ``truth`` with ``prediction``, one per start.

    A method that ignores predictions (NF, IG with true gain) gives the same episode
    whatever the predictions, so when no episode has exactly ``prediction`` it takes the
    ones with the same truth and any prediction tag (the tag sorting first).

    Returns
    -------
    DataFrame
        Rows of ``frame``, sorted by start.

    """
    rows = frame[method.mask(frame) & (frame["truth"] == truth)]
    exact = rows[rows["prediction"] == prediction]
    if len(exact) or method.uses_predictions:
        return exact.sort_values("start")
    first = rows.sort_values(["prediction", "start"]).drop_duplicates("start")
    return first.sort_values("start")


@dataclass(frozen=True)
class AnalysisConfig:
    """What the analysis reads of the workflow config.

    Each experiment is None when its section is absent (then its table, figure and claims
    report "not in this run").

    Parameters
    ----------
    starts : int
        Start locations per condition (``0 .. starts - 1``): a cell with fewer is flagged.
    lambda_default : float
        IG gain affinity of Table I, Fig. 4, Fig. 5 and Table II, metres.
    table1_envs : tuple of str or None
    fig1_env : str or None
    fig1_lambdas : tuple of float
        Lambda grid of Fig. 1 (0 is NF).
    fig4_env : str or None
    fig5_env : str or None
    fig5_c_p : tuple of float
        Prediction ranges of Fig. 5, cells (``inf`` allowed).
    table2_env : str or None
    bootstrap_samples : int
    bootstrap_seed : int
    maps : tuple of (str, str)
        The environments' names and map files (``maps``), for the report's Fig. 3 table.
    fig4_planners : tuple of PlannerEntry or None
        The planners of Fig. 4 (``fig4.planners``); None: the paper's three.
    baselines_envs : tuple of str or None
        Environments of the baselines table (``baselines.envs``); None: not in this run.
    baselines_planners : tuple of PlannerEntry
        Its planners (``baselines.planners``), at their defaults, ``c_p = inf``.
    source : str
        The file it was read from (for messages).

    """

    starts: int
    lambda_default: float
    table1_envs: tuple[str, ...] | None = None
    fig1_env: str | None = None
    fig1_lambdas: tuple[float, ...] = ()
    fig4_env: str | None = None
    fig5_env: str | None = None
    fig5_c_p: tuple[float, ...] = ()
    table2_env: str | None = None
    bootstrap_samples: int = 10000
    bootstrap_seed: int = 0
    maps: tuple[tuple[str, str], ...] = ()
    fig4_planners: tuple[PlannerEntry, ...] | None = None
    baselines_envs: tuple[str, ...] | None = None
    baselines_planners: tuple[PlannerEntry, ...] = ()
    source: str = "<config>"

    def table1_methods(self) -> list[Method]:
        """NF, DA and IG (naive gain, ``lambda_default``) with unlimited predictions."""
        return [NF, Method(DA, c_p=math.inf), self.ig(math.inf)]

    def fig4_methods(self) -> list[Method]:
        """Return the methods of Fig. 4: ``fig4.planners`` if given, else those of Table I."""
        if self.fig4_planners is None:
            return self.table1_methods()
        return list(dict.fromkeys(method_of(e) for e in self.fig4_planners))

    def baselines_methods(self) -> list[Method]:
        """Return the methods of the baselines table, in the config's order, each once."""
        return list(dict.fromkeys(method_of(e) for e in self.baselines_planners))

    def ig(self, c_p: float, lambda_m: float | None = None, gain: str = "naive") -> Method:
        """IG with ``gain`` at ``lambda_m`` (default ``lambda_default``) and range ``c_p``."""
        lam = self.lambda_default if lambda_m is None else lambda_m
        return method_of(PlannerEntry(IG, {"gain": gain, "lambda_m": lam}), c_p)


def load_analysis_config(path: str | Path) -> AnalysisConfig:
    """Read the analysis settings of a workflow config YAML.

    Keys the analysis does not use are ignored (the workflow validates the whole file
    against its schema); the ones it uses are checked here.

    Raises
    ------
    ConfigError
        Naming the file, the key, the bad value and what was expected.

    """
    try:
        doc = safe_load_text(Path(path).read_text(encoding="utf-8"), str(path))
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot read the workflow config ({exc})") from exc
    if not isinstance(doc, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {doc!r}")
    return analysis_config(doc, str(path))


def analysis_config(doc: dict[str, Any], source: str = "<config>") -> AnalysisConfig:
    """Build an :class:`AnalysisConfig` from a workflow config mapping (see the loader)."""
    r = _Reader(doc, source)
    stats = r.section("stats")
    fig4, baselines = r.section("fig4"), r.section("baselines")
    fig4_planners = None
    if fig4 is not None and fig4.get("planners") is not None:
        fig4_planners = tuple(planner_entries(fig4["planners"], f"{source}: fig4.planners"))
    base_planners: tuple[PlannerEntry, ...] = ()
    if baselines is not None:
        base_planners = tuple(
            planner_entries(baselines.get("planners"), f"{source}: baselines.planners")
        )
    return AnalysisConfig(
        starts=r.integer(doc, "starts", minimum=1),
        lambda_default=r.number(doc, "lambda_default"),
        table1_envs=r.names(r.section("table1"), "table1.envs"),
        fig1_env=r.name(r.section("fig1"), "fig1.env"),
        fig1_lambdas=r.numbers(r.section("fig1"), "fig1.lambdas"),
        fig4_env=r.name(r.section("fig4"), "fig4.env"),
        fig5_env=r.name(r.section("fig5"), "fig5.env"),
        fig5_c_p=r.numbers(r.section("fig5"), "fig5.c_p", minimum=0.0),
        table2_env=r.name(r.section("table2"), "table2.env"),
        bootstrap_samples=r.integer(stats, "stats.bootstrap_samples", 10000, minimum=1),
        bootstrap_seed=r.integer(stats, "stats.bootstrap_seed", 0, minimum=0),
        maps=r.maps(),
        fig4_planners=fig4_planners,
        baselines_envs=r.names(baselines, "baselines.envs"),
        baselines_planners=base_planners,
        source=source,
    )


@dataclass(frozen=True)
class _Reader:
    doc: dict[str, Any]
    source: str

    def fail(self, key: str, value: Any, expected: str) -> ConfigError:
        return ConfigError(f"{self.source}: {key} = {value!r}; expected {expected}")

    def section(self, key: str) -> dict[str, Any] | None:
        value = self.doc.get(key)
        if value is not None and not isinstance(value, dict):
            raise self.fail(key, value, "a mapping")
        return value

    def maps(self) -> tuple[tuple[str, str], ...]:
        value = self.doc.get("maps", {})
        if not isinstance(value, dict) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in value.items()
        ):
            raise self.fail("maps", value, "a mapping of environment names to map files")
        return tuple(value.items())

    def integer(
        self, sec: dict[str, Any] | None, key: str, default: int | None = None, minimum: int = 0
    ) -> int:
        value = (sec or {}).get(key.split(".")[-1], default)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(key, value, f"an integer >= {minimum}")
        return value

    def number(self, sec: dict[str, Any], key: str) -> float:
        value = sec.get(key)
        out = _number(value)
        if out is None or not math.isfinite(out):
            raise self.fail(key, value, "a finite number")
        return out

    def name(self, sec: dict[str, Any] | None, key: str) -> str | None:
        if sec is None:
            return None
        value = sec.get(key.split(".")[-1])
        if not isinstance(value, str) or not value:
            raise self.fail(key, value, "an environment name")
        return value

    def names(self, sec: dict[str, Any] | None, key: str) -> tuple[str, ...] | None:
        if sec is None:
            return None
        value = sec.get(key.split(".")[-1])
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise self.fail(key, value, "a non-empty list of environment names")
        return tuple(value)

    def numbers(
        self, sec: dict[str, Any] | None, key: str, minimum: float = -math.inf
    ) -> tuple[float, ...]:
        if sec is None:
            return ()
        value = sec.get(key.split(".")[-1])
        out = [_number(v) for v in value] if isinstance(value, list) and value else [None]
        if any(v is None or math.isnan(v) or v < minimum for v in out):
            raise self.fail(key, value, f"a non-empty list of numbers >= {minimum:g} (or inf)")
        return tuple(sorted(float(v) for v in out if v is not None))


def _number(value: Any) -> float | None:
    """Return a YAML number, or ``inf`` / ``.inf`` written as text; None for anything else."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str) and value.strip().lower() in ("inf", ".inf", "+inf", "+.inf"):
        return math.inf
    return None


def in_config(frame: pd.DataFrame, cfg: AnalysisConfig) -> pd.DataFrame:
    """Return the episodes whose start is one the config asks for (``start < cfg.starts``)."""
    return frame[frame["start"] < cfg.starts]


def fig1_points(cfg: AnalysisConfig) -> list[tuple[str, float, Method]]:
    """Fig. 1's points: (gain, lambda, method) for both estimators and every lambda.

    Naive gain runs without predictions (``c_p = 0``), true gain ignores them; lambda = 0
    is nearest frontier (IG with lambda 0 is exactly NF), shared by both curves.

    >>> cfg = AnalysisConfig(starts=2, lambda_default=4.0, fig1_env="maze", fig1_lambdas=(0, 2))
    >>> for gain, lam, m in fig1_points(cfg):
    ...     print(gain, lam, m.label)
    naive 0 NF
    naive 2 IG (naive, λ=2, c_p=0)
    true 0 NF
    true 2 IG (true, λ=2)

    """
    return [
        (gain, lam, NF if lam == 0 else cfg.ig(0.0, lam, gain))
        for gain in ("naive", "true")
        for lam in cfg.fig1_lambdas
    ]


def fig5_points(cfg: AnalysisConfig) -> list[tuple[str, float, Method]]:
    """Fig. 5's points: (planner, c_p, method) for DA and IG (naive, ``lambda_default``)."""
    return [
        (planner, c_p, Method(DA, c_p=c_p) if planner == DA else cfg.ig(c_p))
        for planner in (DA, IG)
        for c_p in cfg.fig5_c_p
    ]


def table2_conditions(env: str) -> list[tuple[str, str, str, str]]:
    """Table II's rows per method: (environment, prediction, truth tag, prediction tag).

    >>> table2_conditions("office")[1]
    ('cluttered', 'clean', 'office_cluttered', 'clean')
    """
    return [
        ("clean", "clean", env, SAME),
        ("cluttered", "clean", cluttered(env), CLEAN),
        ("cluttered", "cluttered", cluttered(env), CLUTTERED),
    ]


def required(value: T | None, cfg: AnalysisConfig, section: str) -> T:
    """Return ``value``, or raise when the config's ``section`` is absent (``value`` None).

    >>> required(None, AnalysisConfig(starts=1, lambda_default=1.0), "fig1")
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: <config>: no fig1 section; this experiment is not in the config
    """
    if value is None:
        raise ConfigError(
            f"{cfg.source}: no {section} section; this experiment is not in the config"
        )
    return value
