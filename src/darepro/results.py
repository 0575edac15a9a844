"""Episode result files: ``result.json``, written atomically, read back by the analysis.

A result file holds the metrics of one episode (``d_T_m``, ``steps``, ``plans``,
``termination``), its curves c(d) and f(d), the time per phase, and everything needed to
rerun it: the map file and its digest, the start cell and position, and the full
configuration. Everything but ``timings_s`` is deterministic: the same inputs give the same
file, byte for byte, once ``timings_s`` is removed.
"""

from __future__ import annotations

import glob
import json
import math
import tempfile
from pathlib import Path
from typing import Any

from darepro import __version__
from darepro.config import EpisodeConfig, to_mapping
from darepro.errors import ConfigError
from darepro.sim.episode import EpisodeResult
from darepro.world.mapfile import write_text_atomic
from darepro.world.truth import World

RESULT_FORMAT = 1


def result_document(
    result: EpisodeResult,
    world: World,
    start: tuple[int, int],
    config: EpisodeConfig,
    start_index: int | None = None,
    prediction_map: str | None = None,
    tags: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Return the plain-data document of one episode (see the module docstring)."""
    x, y = world.frame.center_of(start).tolist()
    return {
        "format": RESULT_FORMAT,
        "darepro_version": __version__,
        "d_T_m": result.d_T_m,
        "steps": result.steps,
        "plans": result.plans,
        "termination": result.termination,
        "fallbacks": result.fallbacks,
        "known_interior_fraction": result.known_interior_fraction,
        "known_start_component_fraction": result.known_interior_fraction,
        "known_whole_interior_fraction": result.known_whole_interior_fraction,
        "explored": result.explored,
        "map": {
            "path": world.walls.name,
            "sha256": world.walls.digest(),
            "segments": len(world.walls),
            "interior_area_m2": world.interior_area_m2,
            "prediction_map": prediction_map,
        },
        "start": {"index": start_index, "cell": [start[0], start[1]], "xy_m": [x, y]},
        "config": to_mapping(config),
        "curves": {
            "distance_m": result.distance_m.tolist(),
            "coverage_m2": result.coverage_m2.tolist(),
            "frontier_cells": result.frontier_cells.tolist(),
        },
        "tags": dict(tags or {}),
        "extra": result.extra,
        "timings_s": result.timings_s,
    }


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return "inf" if obj > 0 else ("-inf" if obj < 0 else "nan")
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return obj


def write_result(path: str | Path, document: dict[str, Any]) -> None:
    """Write a result document as JSON, atomically (never a half-written file)."""
    write_text_atomic(path, json.dumps(_clean(document), indent=1, allow_nan=False) + "\n")


def read_result(path: str | Path) -> dict[str, Any]:
    """Read a result document."""
    with open(path, encoding="utf-8") as fh:
        doc: dict[str, Any] = json.load(fh)
    return doc


def check_output_dir(path: str | Path, what: str = "--out") -> Path:
    """Return ``path`` if a directory can be created or written there, else raise.

    Checked before an episode's first step, so that a bad ``--out`` costs nothing: the path
    must not be empty or a file, its nearest existing ancestor must be a directory, and a
    file can be created in that directory (tried and removed at once; no other trace).

    Raises
    ------
    ConfigError
        Naming the option and the path.

    """
    text = str(path)
    if not text.strip():
        raise ConfigError(f"{what}: empty path; expected an output directory")
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{what}: {text!r} is a file; expected a directory")
    if (p / "result.json").is_dir():
        raise ConfigError(f"{what}: {str(p / 'result.json')!r} is a directory; expected none")
    check_writable_parent(p, what)
    return p


def check_writable_parent(path: Path, what: str, target: Path | None = None) -> None:
    """Raise :class:`ConfigError` unless directory ``path`` can be created or written in.

    ``target`` (default ``path``) is the file or directory named in the message.
    """
    anc = path
    path = target if target is not None else path
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise ConfigError(f"{what}: cannot create {str(path)!r}: {str(anc)!r} is not a directory")
    try:
        with tempfile.TemporaryFile(dir=anc, prefix=".darepro-probe-"):
            pass
    except OSError as exc:
        raise ConfigError(
            f"{what}: cannot create {str(path)!r}: {str(anc)!r} is not writable ({exc.strerror})"
        ) from None


def sweep_orphans(out: Path, record: Path | None) -> list[Path]:
    """Remove the temporary files a killed run of the same episode left behind.

    Atomic writes go through hidden temporary files beside their target
    (``.result.json.XXXX.tmp``, and ``.NAME.rrd.XXXX.part`` for a recording); a SIGKILL
    leaves them. Called when the same job starts again, whose outputs these are.

    Returns
    -------
    list of Path
        The files removed.

    """
    patterns = [out / f".{glob.escape('result.json')}.*.tmp"]
    if record is not None:
        patterns.append(
            Path(glob.escape(str(record.parent))) / f".{glob.escape(record.name)}.*.part"
        )
    removed = []
    for pattern in patterns:
        for f in glob.glob(str(pattern)):
            fp = Path(f)
            if fp.is_file():
                fp.unlink(missing_ok=True)
                removed.append(fp)
    return removed
