"""Frontier tour (Kulich, Faigl and Preucil, ICRA 2011), as in the authors' public code.

"On distance utility in the exploration task": the next goal is the first frontier of a
shortest tour through all frontier clusters that starts at the robot.

Clusters
    The frontier cells of the local window (``prediction.window_m``, the window DA and IG
    score, grown by ``path.local_margin_m``) split into 8-connected segments; a segment is
    represented by its cell nearest to the robot (the first the robot's search, kept inside
    the window, settles). Only the ``max_clusters`` nearest segments enter the tour (the
    cap keeps a plan's cost bounded). With no frontier reachable inside the window, the
    nearest frontier anywhere is the goal (``fallback``), as for DA and IG.
Distances
    From the robot: the shortest 8-connected path length through known free cells
    (:mod:`darepro.sim.paths`), the length the robot will drive. Between two
    representatives: with ``between = "path"`` the same (one search per representative and
    plan), with ``between = "octile"`` (default) the octile distance, the length of the
    shortest 8-connected path if nothing were in the way (a lower bound). The searches cost
    too much for the 20 s office budget (a plan happens at almost every step; see
    docs, "Planners"). The predictions are not used.
Tour
    An open tour (a Hamiltonian path) from the robot. Up to :data:`EXACT_UP_TO`
    representatives it is exact (Held-Karp dynamic programme); beyond, it is solved by
    ``solver`` as a cycle through a dummy node joined to the robot at cost 0 and to every
    representative at a cost longer than any tour, so the shortest cycle is the shortest
    open tour plus a constant: ``elkai`` (LKH-3) or ``christofides`` (networkx). Both are
    deterministic; ``benchmarks/bench_tsp.py`` compares them on tour length and time.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from darepro.config import spec
from darepro.sim.planners import register_planner, register_variant
from darepro.sim.planners.base import Decision, PlanningContext
from darepro.sim.planners.nearest_candidates import nearest_candidates

EXACT_UP_TO = 12
"""Up to this many clusters the open tour is exact (Held-Karp, ``2^n n^2`` steps)."""
_SCALE = 100.0
"""Distances (cells) are rounded to 1/100 cell for LKH, which works on (32-bit) integers."""


@dataclass(frozen=True)
class TspParams:
    """Parameters of the frontier-tour planner."""

    solver: str = field(
        default="elkai",
        metadata=spec(
            "TSP solver beyond the exact size: elkai (LKH-3) or christofides (networkx)",
            choices=("elkai", "christofides"),
        ),
    )
    max_clusters: int = field(
        default=10,
        metadata=spec("frontier segments in the tour, the nearest first", ge=1, le=500),
    )
    between: str = field(
        default="octile",
        metadata=spec(
            "distance between two frontier segments: octile (no obstacles, a lower bound) "
            "or path (through known free cells; one search per segment and plan)",
            choices=("octile", "path"),
        ),
    )
    lkh_runs: int = field(
        default=1, metadata=spec("LKH runs per tour (elkai solver)", ge=1, le=100)
    )


@register_planner(
    "tsp",
    params=TspParams,
    label="TSP",
    title="Frontier TSP",
    colour="#dd8452",
    marker="D",
    uses_predictions=False,
    path_params=(("", "solver"),),
    rules=("candidates",),
)
def frontier_tour(ctx: PlanningContext, params: TspParams) -> Decision | None:
    """Frontier tour: go to the first frontier of the shortest open tour through all clusters.

    Utility
        ``-L`` in metres, ``L`` the length of the open tour from the robot through the
        representatives of the ``max_clusters`` nearest frontier segments (module
        docstring). The goal is the tour's first representative.
    Inputs
        The robot's map only; predictions are ignored.
    Tie-breaking
        Equal tours: the first found (exact: orders in lexicographic order of the
        representatives, nearest first; solvers: deterministic).
    Termination
        Returns None when no frontier is reachable through known free cells.
    Public code
        Under the public code's candidates rule (``protocol.candidates = "nearest"``), its
        tour (:func:`tour_of_nearest`).
    """
    h, w = ctx.frame.shape
    frontier = ctx.robot_map.frontier
    cell = ctx.frame.cell_size
    win = ctx.local_window(ctx.services.search_margin)
    box = frontier[win.slices()]
    seg_box, n_segments = ndimage.label(box, structure=np.ones((3, 3), dtype=np.int64))
    segments = np.zeros((h, w), dtype=np.int64)
    segments[win.slices()] = seg_box
    need = min(params.max_clusters, n_segments)
    found = np.zeros(0, dtype=np.int64)
    if need:
        # Search only as far as the nearest `need` segments of the window: settle frontier
        # cells in growing batches until that many segments are seen (or nothing more is
        # reachable); the truncated search settles what a full one would, in its order.
        stop = 32 * need
        while True:
            robot_res = ctx.search_from_robot(stop_after=stop, region=win.bounds)
            found = robot_res.targets_found
            lab = segments.ravel()[found]
            if len(np.unique(lab)) >= need or len(found) < stop:
                break
            stop *= 4
    if len(found) == 0:
        # No frontier reachable inside the window: the nearest one anywhere (fallback).
        res = ctx.search_from_robot(stop_after=1)
        if len(res.targets_found) == 0:
            return None
        goal = int(res.targets_found[0])
        d_m = float(res.length(goal)) * cell
        return ctx.decision_to(res, goal, score=-d_m, fallback=True, info={"d_m": d_m})
    _, first = np.unique(lab, return_index=True)
    reps = found[np.sort(first)][: params.max_clusters]  # settle order: nearest first
    k = len(reps)
    s = cell
    d = np.zeros((k + 1, k + 1), dtype=np.float64)
    d[0, 1:] = d[1:, 0] = robot_res.length(reps)
    if k > 1 and params.between == "path":
        robot_res = robot_res.detached()  # kept across the representatives' searches
        rep_mask = np.zeros((h, w), dtype=np.bool_)
        rep_mask.ravel()[reps] = True
        m = ctx.robot_map
        for i, rep in enumerate(reps):
            at = (int(rep // w), int(rep % w))
            r = ctx.search.search(at, m.free, m.penalty, rep_mask, stop_after=k)
            d[i + 1, 1:] = r.length(reps)
        d = np.minimum(d, d.T)  # equal up to rounding; exactly symmetric for the solvers
    elif k > 1:
        dr = np.abs(reps[:, None] // w - reps[None, :] // w).astype(np.float64)
        dc = np.abs(reps[:, None] % w - reps[None, :] % w).astype(np.float64)
        d[1:, 1:] = np.maximum(dr, dc) + (math.sqrt(2.0) - 1.0) * np.minimum(dr, dc)
    order = open_tour(d, params.solver, params.lkh_runs)
    goal = int(reps[order[0] - 1])
    nodes = [0, *order]
    tour_cells = float(sum(d[a, b] for a, b in itertools.pairwise(nodes)))
    rank = np.empty(k, dtype=np.float64)
    rank[np.asarray(order) - 1] = np.arange(k, dtype=np.float64)
    return ctx.decision_to(
        robot_res,
        goal,
        score=-tour_cells * s,
        candidates=np.stack([reps // w, reps % w], axis=1),
        candidate_scores=-rank,
        info={"tour_m": tour_cells * s, "d_m": float(d[0, order[0]]) * s, "clusters": float(k)},
    )


@register_variant("tsp", candidates="nearest")
def tour_of_nearest(ctx: PlanningContext, params: TspParams) -> Decision | None:
    """Go to the first candidate of a Christofides tour, as the public code's frontier tour.

    Candidates
        The nearest frontiers (:func:`~darepro.sim.planners.nearest_candidates.nearest_candidates`).
    Graph
        The complete graph on the candidates, each edge weighing the public code's distance
        between its ends (steps of the robot's searches, plus one), built as the public
        code builds it: its vertices the set of the candidates and the robot's cell, less
        the robot's cell, each a point ``(col, row)``, the edges in the order of
        :func:`itertools.combinations` over that set.
    Tour
        ``networkx.approximation.christofides`` on it; the tour (a cycle) is cut where
        dropping the edge ``u - v`` and joining the robot to ``v`` (or, the other way round,
        to ``u``) saves the most, the first such cut in the tour's order, and the goal is
        the first vertex after the robot.
    Single candidate
        A graph of one vertex has no edges; the public code raises there (networkx's
        Christofides needs at least two vertices). darepro goes to that candidate, and
        records it (the decision's ``event``).
    """
    import networkx as nx

    res, cands, length = nearest_candidates(ctx)
    if len(cands) == 0:
        return None
    w = ctx.frame.shape[1]
    s = ctx.frame.cell_size
    if len(cands) == 1:
        d = float(length[0]) + 1.0
        return ctx.decision_to(
            res,
            int(cands[0]),
            -d * s,
            info={"d_m": float(length[0]) * s},
            event="single_candidate: one frontier to tour; the public code's Christofides "
            "raises on the empty graph (networkx: connectivity is undefined for the null graph)",
        )
    # the public code's distances (steps + 1) from every candidate to every other, as np.int64
    rc = np.stack([cands // w, cands % w], axis=1)
    steps = _pairwise_steps(ctx, rc)
    robot = (int(ctx.robot[1]), int(ctx.robot[0]))
    points = [(int(c), int(r)) for r, c in rc.tolist()]
    index = {p: i for i, p in enumerate(points)}
    robot_d = (length + 1.0).astype(np.int64)
    between = steps + 1

    def dist(a: tuple[int, int], b: tuple[int, int]) -> np.int64:
        if a == robot:
            return np.int64(robot_d[index[b]])
        return np.int64(between[index[a], index[b]])

    keys = {p: None for p in points}
    keys[robot] = None
    vertices = set(keys) - {robot}  # (the set's order is the public code's, as it is built so)
    g = nx.Graph()
    g.add_weighted_edges_from(
        (a, b, between[index[a], index[b]]) for a, b in itertools.combinations(vertices, 2)
    )
    tour = nx.approximation.christofides(g)

    def saving(cut: tuple[int, bool]) -> np.int64:
        i, flip = cut
        u, v = tour[i - 1 : i + 1]
        return dist(u, v) - dist(robot, u if flip else v)

    i, flip = max(itertools.product(range(1, len(tour)), (False, True)), key=saving)
    route = tour[i:-1] + tour[:i]
    if flip:
        route = route[::-1]
    first = route[0]
    goal = first[1] * w + first[0]
    total = int(dist(robot, first)) + sum(int(dist(a, b)) for a, b in itertools.pairwise(route))
    order = {p: k for k, p in enumerate(route)}
    return ctx.decision_to(
        res,
        goal,
        -float(dist(robot, first)) * s,
        candidates=rc,
        candidate_scores=-np.array([order[p] for p in points], dtype=np.float64),
        info={"tour_m": total * s, "d_m": float(dist(robot, first) - 1) * s},
    )


def _pairwise_steps(ctx: PlanningContext, cells: NDArray[np.int64]) -> NDArray[np.int64]:
    """Breadth-first steps between every two of ``cells`` (K, 2) over the passable cells."""
    h, w = ctx.frame.shape
    k = len(cells)
    mask = np.zeros((h, w), dtype=np.bool_)
    mask[cells[:, 0], cells[:, 1]] = True
    bf = ctx.services.breadth_work
    bf.set_passable(ctx.passable)
    flat = cells[:, 0] * w + cells[:, 1]
    out = np.zeros((k, k), dtype=np.int64)
    for i in range(k):
        r = bf.search((int(cells[i, 0]), int(cells[i, 1])), mask)
        out[i] = r.steps(flat)
    return out


def open_tour(
    d: NDArray[np.float64], solver: str = "elkai", lkh_runs: int = 1, exact_up_to: int = EXACT_UP_TO
) -> list[int]:
    """Return the shortest open tour from node 0 through every other node (approximately).

    Parameters
    ----------
    d : ndarray of shape (n, n), float64
        Symmetric distances, finite.
    solver : str
        ``elkai`` or ``christofides``, used beyond :data:`EXACT_UP_TO` nodes besides 0.
    lkh_runs : int
        LKH runs (elkai).
    exact_up_to : int
        Largest number of nodes besides 0 solved exactly (benchmarks set 0).

    Returns
    -------
    list of int
        The nodes ``1 .. n-1`` in visiting order.

    Examples
    --------
    >>> d = np.array([[0, 1, 2, 3], [1, 0, 1, 2], [2, 1, 0, 1], [3, 2, 1, 0]], float)
    >>> open_tour(d)
    [1, 2, 3]

    """
    n = d.shape[0]
    if n <= 2:
        return list(range(1, n))
    if n - 1 <= exact_up_to:
        out = np.zeros(n - 1, dtype=np.int64)
        _held_karp(np.ascontiguousarray(d, dtype=np.float64), out)
        return [int(v) for v in out]
    # The dummy node n: 0 to the robot, `big` to every other node, so the shortest cycle
    # enters and leaves it through the robot and one path end.
    big = float(n * d.max()) + 1.0  # longer than any open tour
    full = np.zeros((n + 1, n + 1), dtype=np.float64)
    full[:n, :n] = d
    full[n, 1:n] = full[1:n, n] = big
    if solver == "elkai":
        import elkai

        matrix = np.rint(full * _SCALE).astype(np.int64).tolist()
        cycle = list(elkai.DistanceMatrix(matrix).solve_tsp(runs=lkh_runs))[:-1]
    elif solver == "christofides":
        import networkx as nx

        g = nx.Graph()
        for a in range(n + 1):
            for b in range(a + 1, n + 1):
                g.add_edge(a, b, weight=float(full[a, b]))
        cycle = list(nx.approximation.christofides(g, weight="weight"))[:-1]
    else:
        raise ValueError(f"unknown TSP solver {solver!r}; expected elkai or christofides")
    return _cut(cycle, d, n)


def _cut(cycle: list[int], d: NDArray[np.float64], n: int) -> list[int]:
    """Return the open tour from 0 along ``cycle`` (either way), without dummy node ``n``."""
    i = cycle.index(0)
    cycle = cycle[i:] + cycle[:i]
    paths = [[v for v in cycle[1:] if v != n], [v for v in cycle[:0:-1] if v != n]]
    costs = [d[0, p[0]] + sum(d[a, b] for a, b in itertools.pairwise(p)) for p in paths]
    return paths[int(np.argmin(costs))]


@numba.njit(cache=True)
def _held_karp(d: NDArray[np.float64], out: NDArray[np.int64]) -> None:  # pragma: no cover
    """Exact open tour from node 0 through nodes 1..n-1 into ``out`` (ties: smaller index)."""
    m = d.shape[0] - 1
    full = (1 << m) - 1
    cost = np.full((1 << m, m), np.inf)
    back = np.full((1 << m, m), -1, dtype=np.int64)
    for j in range(m):
        cost[1 << j, j] = d[0, j + 1]
    for mask in range(1, full + 1):
        for j in range(m):
            if not (mask >> j) & 1 or cost[mask, j] == np.inf:
                continue
            c = cost[mask, j]
            for k in range(m):
                if (mask >> k) & 1:
                    continue
                nxt = mask | (1 << k)
                v = c + d[j + 1, k + 1]
                if v < cost[nxt, k]:
                    cost[nxt, k] = v
                    back[nxt, k] = j
    best = 0
    for j in range(1, m):
        if cost[full, j] < cost[full, best]:
            best = j
    mask = full
    j = best
    for i in range(m - 1, -1, -1):
        out[i] = j + 1
        pj = back[mask, j]
        mask ^= 1 << j
        j = pj
