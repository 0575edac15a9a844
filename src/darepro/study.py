"""The map study's design: families of maps, protocols, planners, and the jobs that run them.

The paper's Table I rests on three maps. The study asks its question on many: is distance
advantage (DA) shorter than nearest frontier (NF) map after map, and does its gain grow
with the map's connectivity? Its design is the ``study`` section of the workflow config
(``workflow/study.yaml``, schema ``workflow/schemas/study.schema.yaml``, rules
``workflow/rules/study.smk``, target ``snakemake --cores 2 study``):

* **families** of maps: a *generated* family is ``maps`` maps of one generator
  (``darepro make-map GENERATOR --seed S``), seeds ``first_seed`` to
  ``first_seed + maps - 1``, one seed per map; a *folder* family is every map file in a
  folder (segment CSV, map_server YAML, PGM/PNG image with a resolution), its start
  locations taken from ``NAME.starts.csv`` beside a map or sampled (farthest point, seed 0);
* **runs**: for each protocol (``paper``, the default settings, or ``NAME`` for
  ``protocols/NAME.yaml``) the planners and how many maps of each family they run on: the
  first ``N`` maps of the family, or ``all``;
* **starts**: start locations ``0 .. starts-1`` of every map, the same for every planner
  of one protocol (the public code's protocol draws its own, ``protocol.starts``).

Every comparison is with the ``baseline`` planner (NF) of the same protocol on the same
map, so the baseline must run on at least as many maps as any planner of its protocol.

Path scheme (relative to the study directory ``RESULTS/study``)::

    config.yaml                                     the effective study config
    maps/{family}/{map}.csv, .starts.csv, .info.json   a map, its starts, darepro map-info
    episodes/{family}/{protocol}/{planner}/{map}/s{k}/result.json   (+ recording.rrd)
    jobs/{family}/{protocol}/{planner}/c{chunk}.json    CPU time and peak memory of a job
    tables/*.csv, *.md, figures/*.png, STUDY.md        the analysis (darepro.analysis.study)

Maps are made and episodes run ``maps_per_job`` maps to a job (chunk ``c`` holds maps
``c * maps_per_job`` to ``(c + 1) * maps_per_job - 1`` of the family's list), so that
Snakemake and Python start once per chunk, not once per episode.
"""

from __future__ import annotations

import re
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from darepro.errors import ConfigError, UnknownNameError, short_repr

PAPER = "paper"
"""The protocol of the paper: darepro's default episode settings."""
MAP_SUFFIXES = (".csv", ".yaml", ".yml", ".pgm", ".png")
"""Files of a folder family that are maps (a ``*.starts.csv`` is a map's starts, not a map)."""
IMPORT_KEYS = ("resolution", "unknown", "min_obstacle_m2", "close_gaps_m")
"""Options of a folder family that say how its images become walls (``darepro import-map``)."""
_NAME = re.compile(r"[a-z][a-z0-9]*")


@dataclass(frozen=True)
class MapSource:
    """One map of a family.

    Parameters
    ----------
    name : str
        The map's name, unique in its family (``office_0001``, or a folder file's stem in
        lower case with other characters than ``a-z0-9_-`` replaced by ``_``).
    seed : int or None
        The generator seed of a generated map.
    path : str or None
        The source file of a folder family's map.

    """

    name: str
    seed: int | None = None
    path: str | None = None


@dataclass(frozen=True)
class Family:
    """A family of maps: generated from seeds, or every map file of a folder.

    Parameters
    ----------
    name : str
        The family's name (a key of ``study.families``).
    maps : tuple of MapSource
        Its maps, in order (seed order; a folder's files sorted by name).
    generator : str or None
        The generator of a generated family.
    folder : str or None
        The folder of a folder family.
    import_options : dict
        ``darepro import-map`` options of a folder's images (:data:`IMPORT_KEYS`).

    """

    name: str
    maps: tuple[MapSource, ...]
    generator: str | None = None
    folder: str | None = None
    import_options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Run:
    """One planner under one protocol (by name), on the first ``maps`` maps of every family.

    ``maps`` None means every map.
    """

    protocol_name: str
    planner: str
    maps: int | None


@dataclass(frozen=True)
class MapJob:
    """The maps of one chunk of a family, made (or imported) in one job."""

    family: str
    chunk: int
    maps: tuple[MapSource, ...]


@dataclass(frozen=True)
class EpisodeJob:
    """Every start of one planner under one protocol (by name) on the maps of one chunk."""

    family: str
    protocol_name: str
    planner: str
    chunk: int
    maps: tuple[MapSource, ...]


@dataclass(frozen=True)
class Study:
    """The study's design (see the module docstring), read by :func:`study_design`.

    Attributes
    ----------
    families : tuple of Family
    runs : tuple of Run
        In config order: protocols, then planners.
    starts : int
        Start locations per map.
    baseline : str
        The planner every other is compared with (``nf``).
    maps_per_job : int
        Maps per chunk (one job per chunk).
    record : bool
        Whether every episode writes a Rerun recording.
    grid_every : int
        Recordings log every ``grid_every``-th occupancy-grid change.
    seed : int
        Episode seed (first lidar ray angle).

    """

    families: tuple[Family, ...]
    runs: tuple[Run, ...]
    starts: int
    baseline: str
    maps_per_job: int
    record: bool
    grid_every: int
    seed: int

    @property
    def protocols(self) -> tuple[str, ...]:
        """Return the protocols, in config order."""
        return tuple(dict.fromkeys(r.protocol_name for r in self.runs))

    def planners(self, protocol: str) -> tuple[str, ...]:
        """Return the planners of ``protocol``, in config order."""
        return tuple(r.planner for r in self.runs if r.protocol_name == protocol)

    def family(self, name: str) -> Family:
        """Return the family called ``name``."""
        for f in self.families:
            if f.name == name:
                return f
        raise UnknownNameError("study family", name, [f.name for f in self.families])

    def run(self, protocol: str, planner: str) -> Run:
        """Return the run of ``planner`` under ``protocol``."""
        for r in self.runs:
            if (r.protocol_name, r.planner) == (protocol, planner):
                return r
        raise ConfigError(f"study: no run of planner {planner!r} under protocol {protocol!r}")

    def maps_of(self, family: str, protocol: str, planner: str) -> tuple[MapSource, ...]:
        """Return the maps of ``family`` that ``planner`` runs on under ``protocol``."""
        maps = self.family(family).maps
        n = self.run(protocol, planner).maps
        return maps if n is None else maps[:n]

    def chunks(self, maps: Sequence[MapSource]) -> list[tuple[int, tuple[MapSource, ...]]]:
        """Split ``maps`` (a prefix of a family's list) in chunks of :attr:`maps_per_job`."""
        size = self.maps_per_job
        return [(i // size, tuple(maps[i : i + size])) for i in range(0, len(maps), size)]

    def map_jobs(self) -> list[MapJob]:
        """Return every map-making job, family by family."""
        return [MapJob(f.name, c, maps) for f in self.families for c, maps in self.chunks(f.maps)]

    def episode_jobs(self) -> list[EpisodeJob]:
        """Return every episode job: family, protocol, planner, chunk."""
        out = []
        for f in self.families:
            for r in self.runs:
                for c, maps in self.chunks(self.maps_of(f.name, r.protocol_name, r.planner)):
                    out.append(EpisodeJob(f.name, r.protocol_name, r.planner, c, maps))
        return out

    def map_job(self, family: str, chunk: int) -> MapJob:
        """Return the map job of chunk ``chunk`` of ``family``."""
        for c, maps in self.chunks(self.family(family).maps):
            if c == chunk:
                return MapJob(family, c, maps)
        raise ConfigError(f"study: family {family!r} has no chunk {chunk}")

    def episode_job(self, family: str, protocol: str, planner: str, chunk: int) -> EpisodeJob:
        """Return the episode job of one chunk of a planner, protocol and family."""
        for c, maps in self.chunks(self.maps_of(family, protocol, planner)):
            if c == chunk:
                return EpisodeJob(family, protocol, planner, c, maps)
        raise ConfigError(
            f"study: {planner} under {protocol} on family {family!r} has no chunk {chunk}"
        )

    def is_family_chunk(self, family: str, maps: Sequence[MapSource]) -> bool:
        """Return whether ``maps`` are exactly one of the family's chunks (its map jobs)."""
        return any(tuple(maps) == j.maps for j in self.map_jobs() if j.family == family)

    @property
    def episodes(self) -> int:
        """Return the number of episodes of the study."""
        return sum(len(j.maps) for j in self.episode_jobs()) * self.starts


# --------------------------------------------------------------------------------------
# Paths (relative to the study directory)


def map_path(family: str, name: str) -> str:
    """Return the segment CSV of a map: ``maps/{family}/{name}.csv``."""
    return f"maps/{family}/{name}.csv"


def starts_path(family: str, name: str) -> str:
    """Return the start locations of a map: ``maps/{family}/{name}.starts.csv``."""
    return f"maps/{family}/{name}.starts.csv"


def info_path(family: str, name: str) -> str:
    """Return the map-info figures of a map: ``maps/{family}/{name}.info.json``."""
    return f"maps/{family}/{name}.info.json"


def episode_dir(family: str, protocol: str, planner: str, name: str, start: int | str) -> str:
    """Return the directory of one episode's ``result.json`` (and ``recording.rrd``)."""
    return f"episodes/{family}/{protocol}/{planner}/{name}/s{start}"


def job_cost_path(family: str, protocol: str, planner: str, chunk: int | str) -> str:
    """Return the file of one episode job's CPU time and peak memory."""
    return f"jobs/{family}/{protocol}/{planner}/c{chunk}.json"


def result_paths(study: Study) -> list[str]:
    """Return every episode's ``result.json``, relative to the study directory."""
    return [
        f"{episode_dir(j.family, j.protocol_name, j.planner, m.name, k)}/result.json"
        for j in study.episode_jobs()
        for m in j.maps
        for k in range(study.starts)
    ]


def protocol_file(protocol: str, root: str | Path) -> Path | None:
    """Return the episode config of ``protocol``: None (the paper's), or a protocol file."""
    return None if protocol == PAPER else Path(root) / "protocols" / f"{protocol}.yaml"


# --------------------------------------------------------------------------------------
# Reading the config section


def study_design(
    section: Mapping[str, Any], root: str | Path | None = None, workdir: str | Path = "."
) -> Study:
    """Read a (schema-validated) ``study`` section into a :class:`Study`.

    Parameters
    ----------
    section : mapping
        The ``study`` section of the workflow config.
    root : path or None
        The repository (where ``protocols/`` is): each protocol's file must exist there.
        None checks no file (the analysis, which only reads results).
    workdir : path
        Where a folder family's relative path starts (the working directory).

    Raises
    ------
    ConfigError
        Naming the key, the bad value and what was expected: an unknown generator, planner
        or protocol, a folder without maps, two maps of a folder with one name, a baseline
        that runs on fewer maps than another planner of its protocol.

    """
    from darepro.sim.planners import get_planner
    from darepro.world.generators import get_environment

    families = []
    for name, spec in section["families"].items():
        where = f"study.families.{name}"
        if spec is None:  # a family of the defaults left out by a later config file
            continue
        if not _NAME.fullmatch(str(name)):
            raise ConfigError(
                f"{where}: {short_repr(name)}; expected a name of lower-case letters and digits"
            )
        if isinstance(spec, Mapping) and "generator" in spec:
            try:
                gen = get_environment(str(spec["generator"])).name
            except UnknownNameError as exc:
                raise ConfigError(f"{where}.generator: {exc}") from None
            first = int(spec.get("first_seed", 1))
            maps = tuple(
                MapSource(generated_name(str(name), s), seed=s)
                for s in range(first, first + int(spec["maps"]))
            )
            families.append(Family(str(name), maps, generator=gen))
        else:
            entry = {"path": spec} if isinstance(spec, str) else dict(spec)
            folder = str(entry["path"])
            opts = {k: entry[k] for k in IMPORT_KEYS if k in entry}
            families.append(
                Family(
                    str(name),
                    folder_maps(folder, workdir, where),
                    folder=folder,
                    import_options=opts,
                )
            )
    if not families:
        raise ConfigError("study.families: every family is left out; expected at least one")
    baseline = str(section.get("baseline", "nf"))
    runs = []
    for protocol, given in section["runs"].items():
        if given is None:  # a protocol of the defaults left out by a later config file
            continue
        where = f"study.runs.{protocol}"
        planners = {p: n for p, n in given.items() if n is not None}  # null: left out
        if not planners:
            raise ConfigError(f"{where}: every planner is left out; expected at least one")
        path = protocol_file(str(protocol), root) if root is not None else None
        if path is not None and not path.is_file():
            raise ConfigError(
                f"{where}: no protocol file {path}; expected {PAPER!r} or the name of a file "
                f"in {path.parent}"
            )
        for planner, n in planners.items():
            try:
                get_planner(str(planner))
            except UnknownNameError as exc:
                raise ConfigError(f"{where}.{planner}: {exc}") from None
            runs.append(Run(str(protocol), str(planner), None if n == "all" else int(n)))
        if baseline not in planners:
            raise ConfigError(
                f"{where}: no run of the baseline planner {baseline!r}; expected it beside "
                f"{', '.join(map(str, planners))}, which are compared with it"
            )
        base_n = planners[baseline]
        for planner, n in planners.items():
            if base_n != "all" and (n == "all" or int(n) > int(base_n)):
                raise ConfigError(
                    f"{where}.{planner}: {n} maps, more than the baseline {baseline}'s "
                    f"{base_n}; expected at most {base_n} (every map compared needs both)"
                )
    if not runs:
        raise ConfigError("study.runs: every protocol is left out; expected at least one")
    record = section.get("record", {})
    return Study(
        families=tuple(families),
        runs=tuple(runs),
        starts=int(section["starts"]),
        baseline=baseline,
        maps_per_job=int(section.get("maps_per_job", 10)),
        record=bool(record.get("enabled", False)),
        grid_every=int(record.get("grid_every", 16)),
        seed=int(section.get("seed", 0)),
    )


def generated_name(family: str, seed: int) -> str:
    """Return the name of a generated map: the family and the seed.

    >>> generated_name("office", 17)
    'office_0017'
    """
    return f"{family}_{seed:04d}"


IMPORT_FLAGS = {
    "resolution": "--resolution",
    "unknown": "--unknown",
    "min_obstacle_m2": "--min-obstacle",
    "close_gaps_m": "--close-gaps",
}
"""The ``darepro import-map`` option of each key of :data:`IMPORT_KEYS`."""


def import_args(options: Mapping[str, Any]) -> str:
    """Return the ``darepro study-maps`` options of a folder family's import options.

    >>> import_args({"resolution": 0.05, "close_gaps_m": 0.2})
    '--resolution=0.05 --close-gaps=0.2'
    """
    return " ".join(f"{IMPORT_FLAGS[k]}={options[k]}" for k in IMPORT_KEYS if k in options)


def map_sources(family: Family, maps: Sequence[MapSource]) -> str:
    """Return the ``darepro study-maps`` options that name a chunk's maps (shell words).

    >>> fam = Family("maze", (), generator="maze")
    >>> map_sources(fam, [MapSource("maze_0001", seed=1), MapSource("maze_0002", seed=2)])
    '--generator maze --seeds 1,2'
    >>> lab = Family("lab", (), folder="f", import_options={"resolution": 0.05})
    >>> map_sources(lab, [MapSource("a b", path="f/a b.png")])
    "--files 'f/a b.png' --resolution=0.05"
    """
    if family.generator is not None:
        return f"--generator {family.generator} --seeds " + ",".join(str(m.seed) for m in maps)
    words = ["--files", *(shlex.quote(str(m.path)) for m in maps)]
    extra = import_args(family.import_options)
    return " ".join([*words, extra] if extra else words)


def episode_rule_name(study: Study, family: str, chunk: int, maps: Sequence[MapSource]) -> str:
    """Return the rule name of the episode jobs of one chunk (``_N`` when it is partial).

    A run on fewer maps than the family has ends in a shorter chunk than the family's map
    job of that index: its rule gets the chunk's size too, ``study_episodes_office_2_5``.
    """
    name = f"study_episodes_{family}_{chunk}"
    return name if study.is_family_chunk(family, maps) else f"{name}_{len(maps)}"


def map_name(stem: str) -> str:
    """Return the study's name of a folder's map file: its stem, lower case, ``a-z0-9_-``.

    >>> map_name("Floor 3 (2024)")
    'floor_3__2024_'
    """
    return re.sub(r"[^a-z0-9_-]", "_", stem.lower())


def folder_maps(
    folder: str, workdir: str | Path = ".", where: str = "folder"
) -> tuple[MapSource, ...]:
    """Every map file of ``folder``, sorted by name, each under its :func:`map_name`.

    A map_server YAML and the image it names are one map (the YAML); ``*.starts.csv``
    files are start locations, not maps.

    Raises
    ------
    ConfigError
        When the folder does not exist, holds no map, or two files get one name.

    """
    from darepro.errors import DareproError
    from darepro.world.mapserver import read_map_yaml

    base = Path(workdir) / folder
    if not base.is_dir():
        raise ConfigError(
            f"{where}: {short_repr(folder)} is not a folder (relative to the working "
            f"directory {Path(workdir).resolve()}); expected a folder of map files"
        )
    files = sorted(
        p
        for p in base.iterdir()
        if p.is_file()
        and p.suffix.lower() in MAP_SUFFIXES
        and not p.name.lower().endswith(".starts.csv")
    )
    named_images = set()
    for p in files:
        if p.suffix.lower() in (".yaml", ".yml"):
            try:
                named_images.add((p.parent / read_map_yaml(p)["image"]).resolve())
            except DareproError as exc:
                raise ConfigError(f"{where}: {exc}") from None
    maps: dict[str, MapSource] = {}
    for p in files:
        if p.resolve() in named_images:
            continue
        name = map_name(p.stem)
        if name in maps:
            raise ConfigError(
                f"{where}: {maps[name].path} and {p} are both map {name!r}; expected "
                "file names that differ in more than case and punctuation"
            )
        maps[name] = MapSource(name, path=str(Path(folder) / p.name))
    if not maps:
        raise ConfigError(
            f"{where}: {short_repr(folder)} holds no map file; expected files ending in "
            f"{', '.join(MAP_SUFFIXES)}"
        )
    return tuple(maps.values())
