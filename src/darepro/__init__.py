"""darepro: reproduction of "Information Gain Is Not All You Need" (Ericson, Pedro, Jensfelt, 2025).

Layout, following the data flow:

* :mod:`darepro.world`: map files, the ground-truth raster, start locations (the
  environment; nothing about the robot);
* :mod:`darepro.sim`: lidar, conservative mapping, frontiers, paths, planners and the
  episode loop (the robot's side);
* at the edge: :mod:`darepro.config`, :mod:`darepro.errors`, :mod:`darepro.results`,
  :mod:`darepro.cli`.

The Python API: :func:`run_episode` (one episode without the command line),
:func:`check_planner` (the planner contract checks), :func:`register_planner`.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

_API = {
    "run_episode": "darepro.api",
    "check_planner": "darepro.api",
    "register_planner": "darepro.sim.planners",
    "EpisodeResult": "darepro.sim.episode",
    "EpisodeConfig": "darepro.config",
}
"""The public Python API, imported on first use (``import darepro`` stays light)."""

__all__ = ["EpisodeConfig", "EpisodeResult", "check_planner", "register_planner", "run_episode"]


def __getattr__(name: str) -> Any:
    if name in _API:
        import importlib

        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'darepro' has no attribute {name!r}")
