"""Episode-wide helpers that planners share: search work arrays, the sensor model, caches.

One :class:`EpisodeServices` lives for one episode. It holds nothing a planner could use to
see the true map except what the paper's oracles allow: the oracle predictor (for map
predictions) and the true sensor model (for the "true gain" estimator).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from darepro.config import SensorConfig
from darepro.sim.breadth_first import BreadthFirst
from darepro.sim.paths import PathSearch
from darepro.sim.predictions import Predictor
from darepro.sim.rays import RaySensor
from darepro.world.truth import World


@dataclass(eq=False)
class EpisodeServices:
    """Helpers shared by all planning steps of one episode.

    Parameters
    ----------
    world : World
        The true environment (used only through the sensor model).
    prediction_world : World
        The environment predictions are drawn from (the true one by default).
    predictor : Predictor
        The oracle predictor: the prediction environment, the local window's half-width
        (``prediction.window_m``) and the prediction range (``prediction.c_p_cells``).
    search_margin : int
        Cells by which the local planners grow the window to search the robot's paths
        (``path.local_margin_m``).
    sensor : SensorConfig
        The lidar (rays and range) of the "true gain" estimator's would-be scans.
    theta0 : float
        Angle of the lidar's first beam, radians.
    search : PathSearch
        Reusable Dijkstra work arrays on the world's grid.
    breadth_first, breadth_work : BreadthFirst
        Breadth-first work arrays: the robot's search of each plan, and the searches from
        other cells.
    rays : RaySensor or None
        The thin-ray lidar in cell units (ray-traversal mapping; also the line-of-sight
        test of line-of-sight motion).
    cache : dict
        Free-form per-episode caches for planners, keyed by planner-chosen names.

    """

    world: World
    prediction_world: World
    predictor: Predictor
    search_margin: int
    sensor: SensorConfig
    theta0: float
    search: PathSearch
    breadth_first: BreadthFirst
    breadth_work: BreadthFirst
    rays: RaySensor | None = None
    cache: dict[str, Any] = field(default_factory=dict)
