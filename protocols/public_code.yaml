# The protocol of the authors' public re-implementation of the paper (README, "Protocols"):
#   darepro episode --config protocols/public_code.yaml --map maps/office.csv --planner da ...
# Every key below differs from darepro's default (the paper protocol). The planner section
# holds IG's parameters of that code (lambda = 3 cells = 0.75 m, true gain); naming another
# planner on the command line (--planner nf or da) replaces it.
sensor:
  n_rays: 360                     # 360 thin rays, 4.5 m (the range is the same)
  max_range_m: 4.5
protocol:
  mapping: ray_traversal          # cells a ray passes are free, hits occupied, 4-neighbour rule
  walls: line                     # walls drawn as lines of cells
  connectivity: 4                 # 4-connected BFS paths ...
  motion: line_of_sight           # ... shortcut in a straight line, waypoints <= 1.5 cells
  waypoint_spacing_cells: 1.5
  path_map: predicted             # every planner's paths use the predicted map
  prediction_extent: all          # every unknown cell predicted (window bounds R and candidates)
  frontiers: adjacent4_decimated  # 4-adjacent frontiers, thinned on a checkerboard
  frontier_min_distance_cells: 1  # the code's "1 < d[u]" with d(robot) = 1: not the robot's cell
  ig_score: log1p                 # lambda ln(1 + G) - d
  ig_gain_at: goal                # G: what one true scan at the goal cell would change
  starts: uniform                 # uniformly random interior cells, seeded
  starts_seed: 42
planner:
  name: ig
  params:
    lambda_m: 0.75
    gain: "true"
