"""darepro: reproduction of "Information Gain Is Not All You Need" (Ericson, Pedro, Jensfelt, 2025).

Layout, following the data flow:

* :mod:`darepro.world`: map files, the ground-truth raster, start locations (the
  environment; nothing about the robot);
* :mod:`darepro.sim`: lidar, conservative mapping, frontiers, paths, planners and the
  episode loop (the robot's side);
* at the edge: :mod:`darepro.config`, :mod:`darepro.errors`, :mod:`darepro.results`,
  :mod:`darepro.cli`.
"""

__version__ = "0.1.0"
