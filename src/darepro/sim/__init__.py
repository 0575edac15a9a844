"""The robot's side: lidar, conservative mapping, frontiers, paths, planners, episodes."""
