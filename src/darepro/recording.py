"""Rerun recordings of episodes: an observer that turns step records into Rerun calls.

The recorder sits at the edge: the episode loop yields :class:`~darepro.sim.episode.StepRecord`
objects, :class:`EpisodeRecorder` turns each into data for an injected
``rerun.RecordingStream``, and nothing in :mod:`darepro.sim` or :mod:`darepro.world` knows
about it. :func:`record_episode` runs a whole episode into an ``.rrd`` file written under a
temporary name and renamed when complete.

What a recording holds
----------------------
Everything under ``/world`` is in the map's own coordinates: metres, x east and y north, as
in the map file (:mod:`darepro.grid`). Rerun's 2D view draws its y axis downwards, so the
entity ``/world`` carries one static transform that mirrors y (``scale (1, -1, 1)``), and
the map view (origin ``/``) shows north up while every logged position stays in metres.
Images (the occupancy grid, the true raster, the predicted cells) are logged unflipped,
row 0 first, each with a static or per-row transform that places pixel ``(col, row)`` on
the square of cell ``(row, col)`` (translation the grid origin, scale the cell size; see
:class:`MapMetres`, the only converter).

* static: ``/world/walls`` (line strips), ``/world/truth`` (ground-truth raster, hidden by
  default), ``/world/start``, the annotation classes of :data:`CLASSES`, ``/meta/config``
  and, at the end, ``/meta/result`` (text documents), recording properties, and a default
  blueprint (map view beside time series, decision log and episode text).
* per scan, on the ``step`` timeline (moves made; step 0 is the scan at the start) and the
  ``distance_mm`` timeline (distance travelled, whole millimetres): ``/world/robot``,
  ``/world/trajectory`` (one segment per step; the map view shows all segments up to the
  cursor), ``/world/scan/hits`` and ``/world/scan/max_range`` (every ``ray_stride``-th
  beam), ``/metrics/*`` scalars, and the occupancy grid ``/world/grid`` (known cells,
  frontier, unobservable) at every ``grid_every``-th step that changed the map.
* per plan: ``/world/plan/path``, ``/world/plan/goal``, ``/world/plan/candidates``
  (coloured by the planner's score, raw scores as ``score``), ``/world/plan/window`` and
  ``/world/plan/prediction``, and a line in the ``/events`` text log (goal, score,
  fallback, termination).

All per-step and per-plan data is buffered and sent in columns (``send_columns``) every
``flush_steps`` steps: one ``log`` call costs tens of microseconds (an image, about half a
millisecond), as much as a whole simulator step.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from numpy.typing import ArrayLike, NDArray

# Rerun's own log lines are off unless RUST_LOG asks for them: a failed file write (a full
# disk, ulimit -f) takes several of them, and darepro reports it itself in one line naming
# the file and the limit (open_recording). Rerun reads RUST_LOG once, when it loads.
os.environ.setdefault("RUST_LOG", "off")

import rerun as rr
import rerun.blueprint as rrb

from darepro import __version__
from darepro.config import EpisodeConfig, from_mapping, spec, to_mapping
from darepro.errors import DareproError, OutputError
from darepro.grid import UNKNOWN, GridFrame
from darepro.output_paths import Output, check_outputs
from darepro.outputs import Staged
from darepro.results import result_document
from darepro.sim.episode import Episode, EpisodeResult, StepRecord
from darepro.sim.planners import Decision
from darepro.world.truth import World

APPLICATION_ID = "darepro"
"""Rerun application id of every darepro recording (a saved blueprint must match it)."""

CLASSES: tuple[tuple[int, str, tuple[int, int, int, int]], ...] = (
    (0, "unknown", (96, 96, 104, 255)),
    (1, "free", (236, 236, 230, 255)),
    (2, "occupied", (24, 24, 28, 255)),
    (3, "frontier", (255, 150, 0, 255)),
    (4, "unobservable", (70, 40, 90, 255)),
    (5, "predicted free", (120, 210, 140, 150)),
    (6, "predicted occupied", (20, 110, 50, 220)),
)
"""Annotation classes ``(id, label, RGBA)`` of ``/world``: the robot's grid uses 0-4, the
predicted cells 5-6."""

FRONTIER, UNOBSERVABLE, PREDICTED_FREE, PREDICTED_OCCUPIED = 3, 4, 5, 6

_PREDICTION_CLASSES = np.array([0, PREDICTED_FREE, PREDICTED_OCCUPIED], dtype=np.uint8)
"""Class of each value of :attr:`Decision.prediction` (UNKNOWN, FREE, OCCUPIED)."""
_NO_PATCH = np.zeros((1, 1), dtype=np.uint8)

_SCORE_RAMP = np.array(  # perceptually ordered, dark (low score) to bright (high score)
    [(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], dtype=np.float64
)


_TOP = _SCORE_RAMP[-1:].astype(np.uint8)  # the colour of a lone candidate


class RecordingError(DareproError):
    """A recording cannot be written (bad path, Rerun disabled, ...)."""


@dataclass(frozen=True)
class RecordingConfig:
    """What an episode recording holds; the defaults keep an office episode within budget."""

    enabled: bool = field(default=True, metadata=spec("write a recording at all"))
    grid_every: int = field(
        default=16,
        metadata=spec(
            "log the occupancy grid at every k-th step that changed the map (and at the "
            "first and last step)",
            ge=1,
            le=1_000_000,
        ),
    )
    ray_stride: int = field(default=8, metadata=spec("log every k-th lidar beam", ge=1, le=100_000))
    prediction_every: int = field(
        default=8,
        metadata=spec(
            "log the predicted cells of every k-th plan that has predictions (and the first)",
            ge=1,
            le=1_000_000,
        ),
    )
    flush_steps: int = field(
        default=500,
        metadata=spec("steps buffered before they are sent to the recording", unit="steps", ge=1),
    )


def recording_config(data: dict[str, Any] | None = None) -> RecordingConfig:
    """Build a validated :class:`RecordingConfig` from plain data (``None`` values ignored)."""
    clean = {k: v for k, v in (data or {}).items() if v is not None}
    return from_mapping(RecordingConfig, clean, "recording")


@dataclass(frozen=True)
class MapMetres:
    """Where a recording draws cells: the map's own metres, x east, y north.

    Parameters
    ----------
    frame : GridFrame
        The world's grid.

    Examples
    --------
    >>> m = MapMetres(GridFrame((-1.0, 2.0), 0.25, (4, 8)))
    >>> m.of_cells([[0, 0], [3, 7]]).tolist()
    [[-0.875, 2.125], [0.875, 2.875]]
    >>> m.box((0, 2, 4, 8))
    ([0.5, 2.25], [0.5, 0.25])
    >>> m.image_transform(0, 4)
    ((0.0, 2.0, 0.0), (0.25, 0.25, 1.0))

    """

    frame: GridFrame

    def of_cells(self, rc: ArrayLike) -> NDArray[np.float32]:
        """Return world points (metres) of cell centres ``(row, col)``, shape (..., 2), float32."""
        c = np.asarray(rc, dtype=np.int64)
        return self.frame.center_of(c.reshape(-1, 2)).reshape(c.shape).astype(np.float32)

    def box(self, window: tuple[int, int, int, int]) -> tuple[list[float], list[float]]:
        """``(centre, half size)`` in metres of a half-open cell window (r0, r1, c0, c1)."""
        r0, r1, c0, c1 = window
        (x0, y0), s = self.frame.origin_xy, self.frame.cell_size
        return [x0 + (c0 + c1) / 2 * s, y0 + (r0 + r1) / 2 * s], [
            (c1 - c0) / 2 * s,
            (r1 - r0) / 2 * s,
        ]

    def image_transform(
        self, row: int = 0, col: int = 0
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Return ``(translation, scale)`` placing an image whose pixel (0, 0) is cell (row, col).

        Rerun draws image pixel ``(u, v)`` (column, row) on the unit square
        ``[u, u + 1] x [v, v + 1]`` of the image's entity; this transform makes that the
        square of cell ``(row + v, col + u)`` in metres, so the image is logged unflipped.
        """
        (x0, y0), s = self.frame.origin_xy, self.frame.cell_size
        return (x0 + col * s, y0 + row * s, 0.0), (s, s, 1.0)


NORTH_UP = rr.Transform3D(scale=(1.0, -1.0, 1.0))
"""The static transform of ``/world``: mirrors y, so that a 2D view (y down) shows north up."""


def _ramp(t: NDArray[np.float64]) -> NDArray[np.uint8]:
    """RGB colours of positions ``t`` in [0, 1] along :data:`_SCORE_RAMP`, shape (M, 3)."""
    knots = np.linspace(0.0, 1.0, len(_SCORE_RAMP))
    rgb = np.stack([np.interp(t, knots, _SCORE_RAMP[:, k]) for k in range(3)], axis=1)
    return np.round(rgb).astype(np.uint8)


def score_colors(scores: NDArray[np.float64]) -> NDArray[np.uint8]:
    """RGB colours of scores, dark for the lowest to bright for the highest, shape (M, 3).

    Non-finite scores are grey; equal scores get the middle colour.

    >>> score_colors(np.array([0.0, 1.0])).tolist()
    [[68, 1, 84], [253, 231, 37]]
    """
    s = np.asarray(scores, dtype=np.float64)
    out = np.full((len(s), 3), 128, dtype=np.uint8)
    ok = np.isfinite(s)
    if not ok.any():
        return out
    lo, hi = float(s[ok].min()), float(s[ok].max())
    t = (s[ok] - lo) / (hi - lo) if hi > lo else np.full(int(ok.sum()), 0.5)
    out[ok] = _ramp(t)
    return out


def decision_colors(scores: NDArray[np.float64], counts: NDArray[np.int64]) -> NDArray[np.uint8]:
    """:func:`score_colors` of consecutive decisions at once, shape (sum(counts), 3).

    ``scores`` holds the decisions' candidate scores one after another, ``counts`` how many
    each has. Each decision is coloured on its own scale, the same colours as
    :func:`score_colors` gives it, and a lone candidate gets the top colour.

    >>> decision_colors(np.array([0.0, 1.0, 5.0]), np.array([2, 1])).tolist()
    [[68, 1, 84], [253, 231, 37], [253, 231, 37]]
    """
    s = np.asarray(scores, dtype=np.float64)
    counts = np.asarray(counts, dtype=np.int64)
    out = np.full((len(s), 3), 128, dtype=np.uint8)
    if not len(s):
        return out
    group = np.repeat(np.arange(len(counts)), counts)
    ok = np.isfinite(s)
    starts = np.cumsum(counts) - counts
    nonempty = counts > 0
    lo = np.full(len(counts), np.inf)
    hi = np.full(len(counts), -np.inf)
    lo[nonempty] = np.minimum.reduceat(np.where(ok, s, np.inf), starts[nonempty])
    hi[nonempty] = np.maximum.reduceat(np.where(ok, s, -np.inf), starts[nonempty])
    lo_s, hi_s = lo[group[ok]], hi[group[ok]]
    spread = hi_s > lo_s
    t = np.full(int(ok.sum()), 0.5)
    t[spread] = (s[ok][spread] - lo_s[spread]) / (hi_s[spread] - lo_s[spread])
    out[ok] = _ramp(t)
    out[(counts == 1)[group]] = _TOP
    return out


def map_blueprint() -> rrb.Blueprint:
    """Return the default layout: the map beside time series, the decision log and the episode."""
    trail = [
        rrb.VisibleTimeRange(
            timeline,
            start=rrb.TimeRangeBoundary.infinite(),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        )
        for timeline in ("step", "distance_mm")
    ]
    map_view = rrb.Spatial2DView(
        name="map",
        # the root's space: /world's transform (y mirrored) puts north up on screen
        origin="/",
        contents="/world/**",
        overrides={
            "/world/trajectory": rrb.VisibleTimeRanges(trail),
            "/world/truth": rrb.EntityBehavior(visible=False),
            # the true walls give the unexplored map away: a toggle, off
            "/world/walls": rrb.EntityBehavior(visible=False),
        },
    )
    everything = rrb.TimeRange(
        start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite()
    )
    series = [
        rrb.TimeSeriesView(
            name=name,
            origin=f"/metrics/{key}",
            plot_legend=rrb.Corner2D.LeftTop,
            axis_x=rrb.TimeAxis(view_range=everything),  # the whole episode, not a window
        )
        for key, name in (
            ("coverage_m2", "coverage (m²)"),
            ("distance_m", "distance travelled (m)"),
            ("frontier_cells", "frontier cells"),
            ("planning_ms", "planning time (ms)"),
        )
    ]
    text = rrb.Tabs(
        rrb.TextLogView(name="decisions", origin="/events"),
        rrb.TextLogView(name="details", origin="/details"),
        rrb.TextDocumentView(name="episode", origin="/meta"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(map_view, rrb.Vertical(*series, text), column_shares=[3, 1]),
        # following the data: the viewer opens at the last step, the whole explored map
        rrb.TimePanel(timeline="step", play_state="following", state="collapsed"),
        collapse_panels=True,
    )


def _offsets(lengths: ArrayLike) -> pa.Array:
    """Arrow int32 offsets ``[0, l0, l0 + l1, ...]`` of consecutive runs of ``lengths``."""
    n = np.asarray(lengths, dtype=np.int64)
    out = np.zeros(len(n) + 1, dtype=np.int32)
    np.cumsum(n, out=out[1:])
    return pa.array(out)


def _strips(points: NDArray[np.float32], lengths: ArrayLike) -> pa.Array:
    """Line strips for ``LineStrips2D.columns``: ``points`` (N, 2) cut into runs of ``lengths``.

    Built directly in Rerun's Arrow layout, which it then uses as is (no per-strip
    conversion).
    """
    inner = rr.components.Position2DBatch(points).as_arrow_array()
    dtype = rr.components.LineStrip2DBatch._ARROW_DATATYPE
    return pa.ListArray.from_arrays(_offsets(lengths), inner, type=dtype)


def _image_buffers(frames: NDArray[np.uint8]) -> pa.Array:
    """Image buffers for ``SegmentationImage.columns``, one per frame of ``frames`` (n, H, W).

    Zero-copy: the Arrow array shares ``frames``' memory, which must not change afterwards.
    """
    n = frames.shape[0]
    size = frames[0].size if n else 0
    flat = pa.Array.from_buffers(pa.uint8(), frames.size, [None, pa.py_buffer(frames)])
    dtype = rr.components.ImageBufferBatch._ARROW_DATATYPE
    return pa.ListArray.from_arrays(_offsets(np.full(n, size)), flat, type=dtype)


@dataclass
class _Buffer:
    """Per-step data waiting to be sent in columns."""

    step: list[int] = field(default_factory=list)
    distance_mm: list[int] = field(default_factory=list)
    distance_m: list[float] = field(default_factory=list)
    coverage_m2: list[float] = field(default_factory=list)
    frontier_cells: list[int] = field(default_factory=list)
    planning_ms: list[float] = field(default_factory=list)
    cell: list[tuple[int, int]] = field(default_factory=list)
    decisions: list[tuple[int, int, Decision]] = field(default_factory=list)
    window_rows: list[bool] = field(default_factory=list)
    events: list[tuple[int, int, str, str]] = field(default_factory=list)
    details: list[tuple[int, int, str, str]] = field(default_factory=list)
    grid_time: list[tuple[int, int]] = field(default_factory=list)
    predictions: list[tuple[int, int, float, float, NDArray[np.uint8]]] = field(
        default_factory=list
    )
    end: tuple[int, int, str, str] | None = None


class EpisodeRecorder:
    """Observer of an episode that logs every :class:`StepRecord` to a Rerun stream.

    Parameters
    ----------
    stream : rerun.RecordingStream
        Where to log (injected: a file sink, a viewer, memory).
    world : World
        The true environment (walls, raster).
    start : tuple of int
        Start cell ``(row, col)``.
    config : EpisodeConfig
        The episode's configuration, stored as metadata.
    settings : RecordingConfig, optional
    title : str, optional
        Recording name shown in the viewer.

    Notes
    -----
    Call it with each record, then :meth:`finish` once with the result (data still
    buffered is lost otherwise). Static data is logged on construction, which also turns
    off the stream's automatic ``log_time`` and ``log_tick`` timelines.

    """

    _GRID_BUFFER_BYTES = 8 * 2**20
    """Grid frames buffered before a flush, bytes."""

    def __init__(
        self,
        stream: rr.RecordingStream,
        world: World,
        start: tuple[int, int],
        config: EpisodeConfig,
        settings: RecordingConfig | None = None,
        title: str | None = None,
    ) -> None:
        self.rec = stream
        self.world = world
        self.settings = settings or RecordingConfig()
        self.m = MapMetres(world.frame)
        self._beams = np.arange(0, config.sensor.n_rays, self.settings.ray_stride)
        steps = self.settings.flush_steps
        self._hit = np.zeros((steps, len(self._beams)), dtype=np.bool_)
        self._hit_xy = np.zeros((steps, len(self._beams), 2), dtype=np.float64)
        self._max_range_xy: NDArray[np.float32] | None = None  # set by the first scan
        self._buf = _Buffer()
        self._last_cell: tuple[int, int] | None = None
        self._pending_grid = 0
        self._had_prediction = False
        self._plans_with_prediction = 0
        shape = world.frame.shape
        self._grid_capacity = max(1, min(256, self._GRID_BUFFER_BYTES // (shape[0] * shape[1])))
        self._frames = self._new_frames()
        self._work = (np.empty(shape, np.uint8), np.empty(shape, np.uint8), np.empty(shape, bool))
        self._log_static(start, config, title)

    def _new_frames(self) -> NDArray[np.uint8]:
        return np.empty((self._grid_capacity, *self.world.frame.shape), dtype=np.uint8)

    # ------------------------------------------------------------------ static data
    def _log_static(self, start: tuple[int, int], config: EpisodeConfig, title: str | None) -> None:
        rec, m, world = self.rec, self.m, self.world
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        name = title or f"{config.planner.name} on {world.walls.name}"
        rec.send_recording_name(name)
        rec.send_property(
            "episode",
            rr.AnyValues(
                map=world.walls.name,
                map_sha256=world.walls.digest(),
                planner=config.planner.name,
                seed=config.seed,
                start_cell=list(start),
                darepro_version=__version__,
            ),
        )
        ctx = [(i, label, rgba) for i, label, rgba in CLASSES]
        rec.log("/world", rr.AnnotationContext(ctx), NORTH_UP, static=True)
        transparent = [(i, label, (*rgba[:3], 0) if i == 0 else rgba) for i, label, rgba in ctx]
        rec.log("/world/plan/prediction", rr.AnnotationContext(transparent), static=True)
        truth = np.where(world.occupied, 2, np.where(world.interior, 1, 0)).astype(np.uint8)
        translation, scale = m.image_transform()
        placed = rr.Transform3D(translation=translation, scale=scale)  # pixel (c, r): cell (r, c)
        rec.log("/world/truth", rr.SegmentationImage(truth, draw_order=-1.0), placed, static=True)
        rec.log("/world/grid", placed, static=True)
        seg = world.walls.segments.astype(np.float32)
        strips = np.stack([seg[:, :2], seg[:, 2:]], axis=1)
        s = world.frame.cell_size  # sizes below in metres: a quarter of a 0.25 m cell and so on
        rec.log(
            "/world/walls",
            rr.LineStrips2D(strips, radii=0.25 * s, colors=(30, 30, 200), draw_order=10.0),
            static=True,
        )
        rec.log(
            "/world/start",
            rr.Points2D(
                m.of_cells([start]),
                radii=rr.Radius.ui_points(6.0),  # the same size at every zoom
                colors=(0, 160, 255),
                labels="start",
                draw_order=45.0,
            ),
            static=True,
        )
        points = {  # path: (radius, colour or None, draw order)
            # robot and goal in UI points: visible at full-map zoom
            "/world/robot": (rr.Radius.ui_points(7.0), (230, 30, 30), 50.0),
            "/world/scan/hits": (0.4 * s, (255, 40, 40), 20.0),
            "/world/scan/max_range": (0.3 * s, (120, 170, 255), 19.0),
            "/world/plan/goal": (rr.Radius.ui_points(6.0), (0, 230, 120), 40.0),
            "/world/plan/candidates": (0.6 * s, None, 35.0),
        }
        for path, (radius, color, order) in points.items():
            style = rr.Points2D.from_fields(radii=radius, colors=color, draw_order=order)
            rec.log(path, style, static=True)
        for path, (radius, color, order) in {
            "/world/trajectory": (0.35 * s, (230, 60, 160), 25.0),
            "/world/plan/path": (rr.Radius.ui_points(2.0), (0, 200, 255), 30.0),
        }.items():
            strips_style = rr.LineStrips2D.from_fields(radii=radius, colors=color, draw_order=order)
            rec.log(path, strips_style, static=True)
        rec.log(
            "/world/plan/prediction",
            rr.SegmentationImage.from_fields(draw_order=2.0),
            static=True,
        )
        rec.log(
            "/world/plan/window",
            rr.Boxes2D.from_fields(radii=0.4 * s, colors=(255, 220, 0), draw_order=3.0),
            static=True,
        )
        for key, label in (
            ("distance_m", "distance travelled (m)"),
            ("coverage_m2", "coverage (m²)"),
            ("frontier_cells", "frontier cells"),
            ("planning_ms", "planning time (ms)"),
        ):
            rec.log(f"/metrics/{key}", rr.SeriesLines(names=label), static=True)
        text = "# Configuration\n\n```json\n" + json.dumps(to_mapping(config), indent=1) + "\n```\n"
        rec.log("/meta/config", rr.TextDocument(text, media_type="text/markdown"), static=True)

    # ------------------------------------------------------------------ per step
    def __call__(self, record: StepRecord) -> None:
        """Buffer one step (and its grid frame when one is due); flush when the buffer is full."""
        b = self._buf
        step = record.step
        dmm = round(record.distance_m * 1000.0)
        b.step.append(step)
        b.distance_mm.append(dmm)
        b.distance_m.append(record.distance_m)
        b.coverage_m2.append(record.coverage_m2)
        b.frontier_cells.append(record.frontier_cells)
        b.planning_ms.append(record.planning_s * 1e3)
        b.cell.append(record.cell)
        sc = record.scan
        if self._max_range_xy is None:
            self._max_range_xy = self._beam_ends(sc.theta0, sc.n_rays, sc.max_range)
        i = len(b.step) - 1
        k = self.settings.ray_stride
        self._hit[i] = sc.hit[::k]
        self._hit_xy[i] = sc.hit_xy[::k]
        if record.decision is not None:
            b.decisions.append((step, dmm, record.decision))
            b.window_rows.append(self._buffer_prediction(step, dmm, record.decision))
        ended = record.termination is not None
        if ended:
            b.end = (step, dmm, f"step {step}: episode ends: {record.termination}", "INFO")
        upd = record.update
        if upd.n_changed or upd.new_unobservable:
            self._pending_grid += 1
        if (
            step == 0
            or self._pending_grid >= self.settings.grid_every
            or (ended and self._pending_grid)
        ):
            self._grid_frame(step, dmm, record)
        if len(b.step) >= self.settings.flush_steps or len(b.grid_time) == self._grid_capacity:
            self.flush()

    def _grid_frame(self, step: int, dmm: int, record: StepRecord) -> None:
        """Copy the robot's map into the next grid frame, as classes of :data:`CLASSES`."""
        m = record.robot_map
        img = self._frames[len(self._buf.grid_time)]
        # grid values are 0 unknown, 1 free, 2 occupied; frontier cells are free
        # (1 + 2 = FRONTIER) and unobservable cells unknown (0 + 4 = UNOBSERVABLE)
        code, layer, mask = self._work
        np.multiply(m.frontier.view(np.uint8), 2, out=code)
        code += m.grid
        np.equal(m.grid, UNKNOWN, out=mask)  # a cell stays marked unobservable once known
        mask &= m.unobservable
        np.multiply(mask.view(np.uint8), 4, out=layer)
        code += layer
        np.copyto(img, code)  # row 0 first: the image's transform places it
        self._buf.grid_time.append((step, dmm))
        self._pending_grid = 0

    def _buffer_prediction(self, step: int, dmm: int, d: Decision) -> bool:
        """Buffer the decision's predicted cells as a patch placed over its window.

        Only every ``prediction_every``-th plan with predictions is logged (the first
        included). A decision without predictions after one with them gets a 1 x 1
        transparent patch, so the old prediction does not stay on screen. Returns whether
        the decision's window is to be logged: not for a thinned prediction, so that the
        window on screen is always the one the prediction on screen was made in.
        """
        if d.prediction is None or d.window is None:
            if self._had_prediction:
                self._buf.predictions.append((step, dmm, 0.0, 0.0, _NO_PATCH))
                self._had_prediction = False
            return True
        self._plans_with_prediction += 1
        if (self._plans_with_prediction - 1) % self.settings.prediction_every:
            return False  # thinned: the viewer shows the last logged prediction and window
        r0, _, c0, _ = d.window
        patch = _PREDICTION_CLASSES[d.prediction]  # row r0 first, as the grid
        x, y, _ = self.m.image_transform(r0, c0)[0]
        self._buf.predictions.append((step, dmm, x, y, patch))
        self._had_prediction = True
        return True

    # ------------------------------------------------------------------ columns
    def flush(self) -> None:
        """Send the buffered steps to the stream in columns."""
        b = self._buf
        if b.step:
            rec, m = self.rec, self.m
            index = _time_columns(b.step, b.distance_mm)
            for key in ("distance_m", "coverage_m2", "frontier_cells", "planning_ms"):
                values = np.asarray(getattr(b, key), dtype=np.float64)
                rec.send_columns(f"/metrics/{key}", index, rr.Scalars.columns(scalars=values))
            robot = m.of_cells(np.asarray(b.cell))
            rec.send_columns("/world/robot", index, rr.Points2D.columns(positions=robot))
            prev = robot[:1] if self._last_cell is None else m.of_cells([self._last_cell])
            segs = np.stack([np.concatenate([prev, robot[:-1]]), robot], axis=1)
            strips = _strips(segs.reshape(-1, 2), np.full(len(segs), 2))
            rec.send_columns("/world/trajectory", index, rr.LineStrips2D.columns(strips=strips))
            self._last_cell = b.cell[-1]
            self._send_scans(index, robot)
            self._send_decisions()
            self._send_predictions()
            self._send_events()
        self._send_grid()
        self._buf = _Buffer()

    def _send_predictions(self) -> None:
        pred = self._buf.predictions
        if not pred:
            return
        patches = [p[4] for p in pred]
        flat = np.concatenate([p.reshape(-1) for p in patches])  # a fresh array: shared below
        buffers = pa.ListArray.from_arrays(
            _offsets([p.size for p in patches]),
            pa.Array.from_buffers(pa.uint8(), flat.size, [None, pa.py_buffer(flat)]),
            type=rr.components.ImageBufferBatch._ARROW_DATATYPE,
        )
        formats = [
            rr.components.ImageFormat(width=p.shape[1], height=p.shape[0], channel_datatype="U8")
            for p in patches
        ]
        translation = np.array([(p[2], p[3], 0.0) for p in pred], dtype=np.float32)
        s = self.world.frame.cell_size
        scale = np.tile(np.array([s, s, 1.0], dtype=np.float32), (len(pred), 1))
        self.rec.send_columns(
            "/world/plan/prediction",
            _time_columns([p[0] for p in pred], [p[1] for p in pred]),
            [
                *rr.SegmentationImage.columns(buffer=buffers, format=formats),
                *rr.Transform3D.columns(translation=translation, scale=scale),
            ],
        )

    def _send_grid(self) -> None:
        times = self._buf.grid_time
        if not times:
            return
        n = len(times)
        h, w = self.world.frame.shape
        fmt = rr.components.ImageFormat(width=w, height=h, channel_datatype="U8")
        cols = rr.SegmentationImage.columns(
            buffer=_image_buffers(self._frames[:n]), format=[fmt] * n
        )
        self.rec.send_columns(
            "/world/grid", _time_columns([t[0] for t in times], [t[1] for t in times]), cols
        )
        self._frames = self._new_frames()  # Rerun may still read the old one

    def _beam_ends(self, theta0: float, n_rays: int, max_range: float) -> NDArray[np.float32]:
        """Offsets (metres) from the robot to the maximum-range end of each logged beam."""
        a = theta0 + self._beams * (2.0 * math.pi / n_rays)
        return (np.stack([np.cos(a), np.sin(a)], axis=1) * max_range).astype(np.float32)

    def _send_scans(self, index: list[rr.TimeColumn], robot_xy: NDArray[np.float32]) -> None:
        n = len(self._buf.step)
        hit = self._hit[:n]
        hits = self._hit_xy[:n][hit].astype(np.float32)  # a copy: the buffers are reused
        self.rec.send_columns(
            "/world/scan/hits",
            index,
            rr.Points2D.columns(positions=hits).partition(hit.sum(axis=1)),
        )
        assert self._max_range_xy is not None
        ends = robot_xy[:, None, :] + self._max_range_xy[None, :, :]
        self.rec.send_columns(
            "/world/scan/max_range",
            index,
            rr.Points2D.columns(positions=ends[~hit]).partition((~hit).sum(axis=1)),
        )

    def _send_decisions(self) -> None:
        dec = self._buf.decisions
        if not dec:
            return
        rec, m, frame = self.rec, self.m, self.world.frame
        steps = [s for s, _, _ in dec]
        index = _time_columns(steps, [m for _, m, _ in dec])
        ds = [d for _, _, d in dec]
        n_path = np.array([len(d.path) for d in ds])
        path_cells = np.concatenate([d.path for d in ds])
        strips = _strips(m.of_cells(path_cells), n_path)
        rec.send_columns("/world/plan/path", index, rr.LineStrips2D.columns(strips=strips))
        goals = np.array([d.goal for d in ds], dtype=np.int64)
        rec.send_columns(
            "/world/plan/goal", index, rr.Points2D.columns(positions=m.of_cells(goals))
        )
        counts = np.array([len(d.candidates) for d in ds])
        cand = np.concatenate([np.asarray(d.candidates, np.int64).reshape(-1, 2) for d in ds])
        scores = np.concatenate([np.asarray(d.candidate_scores, np.float64) for d in ds])
        colors = decision_colors(scores, counts)
        rec.send_columns(
            "/world/plan/candidates",
            index,
            [
                *rr.Points2D.columns(positions=m.of_cells(cand), colors=colors).partition(counts),
                *rr.AnyValues.columns(score=pa.array(scores)).partition(counts),
            ],
        )
        rows = self._buf.window_rows
        shown = [d for d, row in zip(ds, rows, strict=True) if row]
        boxes = [m.box(d.window) for d in shown if d.window is not None]
        if shown:
            rec.send_columns(
                "/world/plan/window",
                _time_columns(
                    [s for (s, _, _), row in zip(dec, rows, strict=True) if row],
                    [m for (_, m, _), row in zip(dec, rows, strict=True) if row],
                ),
                rr.Boxes2D.columns(
                    centers=np.asarray([c for c, _ in boxes], np.float32).reshape(-1, 2),
                    half_sizes=np.asarray([h for _, h in boxes], np.float32).reshape(-1, 2),
                ).partition([int(d.window is not None) for d in shown]),
            )
        # path lengths (metres) of all decisions at once: steps within each path
        step_len = np.where(np.abs(np.diff(path_cells, axis=0)).sum(axis=1) == 2, math.sqrt(2), 1.0)
        ends = np.cumsum(n_path) - 1
        cum = np.concatenate([[0.0], np.cumsum(step_len)])
        lengths_m = (cum[ends] - cum[ends - n_path + 1]) * frame.cell_size
        goal_xy = frame.center_of(goals)
        for (step, dmm, d), length, (x, y) in zip(dec, lengths_m, goal_xy.tolist(), strict=True):
            # short enough to fit the log's column; the rest goes to /details
            text = f"goal ({x:.1f}, {y:.1f}) m, path {length:.1f} m"  # the step is a column
            if d.fallback:
                text += ", fallback"
            self._buf.events.append((step, dmm, text, "WARN" if d.fallback else "INFO"))
            more = (
                f"step {step}: goal cell ({d.goal[0]}, {d.goal[1]}), score {d.score:.4g}, "
                f"{len(d.candidates)} candidates"
            )
            more += "".join(f", {k}={v:.4g}" for k, v in d.info.items())
            if d.fallback:
                more += "; fell back to the nearest frontier outside the window"
            self._buf.details.append((step, dmm, more, "WARN" if d.fallback else "INFO"))

    def _send_events(self) -> None:
        ev = self._buf.events  # decisions, in step order
        if self._buf.end is not None:
            ev.append(self._buf.end)
        for path, lines in (("/events", ev), ("/details", self._buf.details)):
            if lines:
                self.rec.send_columns(
                    path,
                    _time_columns([e[0] for e in lines], [e[1] for e in lines]),
                    rr.TextLog.columns(text=[e[2] for e in lines], level=[e[3] for e in lines]),
                )

    # ------------------------------------------------------------------ the end
    def finish(self, result: EpisodeResult, document: dict[str, Any] | None = None) -> None:
        """Send what is buffered, then the result as metadata (``/meta/result``, properties).

        Parameters
        ----------
        result : EpisodeResult
        document : dict, optional
            The result document (:func:`darepro.results.result_document`); its curves are
            left out of the metadata, since the recording holds them as time series.

        """
        self.flush()
        doc = {k: v for k, v in (document or {}).items() if k != "curves"}
        summary: dict[str, Any] = {
            "d_T_m": result.d_T_m,
            "steps": result.steps,
            "plans": result.plans,
            "termination": result.termination,
            "fallbacks": result.fallbacks,
            "known_interior_fraction": result.known_interior_fraction,
        }
        self.rec.send_property("result", rr.AnyValues(**summary))
        lines = [f"| {k} | {v} |" for k, v in summary.items()]
        text = "# Result\n\n| metric | value |\n|---|---|\n" + "\n".join(lines) + "\n"
        if doc:
            text += "\n```json\n" + json.dumps(doc, indent=1, default=str) + "\n```\n"
        self.rec.log("/meta/result", rr.TextDocument(text, media_type="text/markdown"), static=True)


def _time_columns(steps: ArrayLike, distance_mm: ArrayLike) -> list[rr.TimeColumn]:
    """Return the two timelines of a column: moves made, distance travelled (mm)."""
    return [
        rr.TimeColumn("step", sequence=np.asarray(steps, dtype=np.int64)),
        rr.TimeColumn("distance_mm", sequence=np.asarray(distance_mm, dtype=np.int64)),
    ]


# ---------------------------------------------------------------------- files


def check_record_path(path: str | Path, what: str = "--record") -> Path:
    """Return ``path`` if a recording can be written there, else raise :class:`RecordingError`.

    The name must end in ``.rrd`` and must not be a folder, its folder must be creatable and
    writable (:func:`darepro.output_paths.check_outputs`), and the ``RERUN`` environment variable
    must not turn Rerun off (Rerun would then silently write nothing).
    """
    p = Path(path)
    if p.suffix != ".rrd":
        raise RecordingError(f"{what}: {str(p)!r} must end in .rrd (a Rerun recording)")
    try:
        check_outputs([Output(what, p)])
    except OutputError as exc:
        raise RecordingError(str(exc)) from None
    if rerun_disabled_by_environment():
        raise RecordingError(
            f"{what}: the environment sets RERUN={os.environ['RERUN']!r}, which makes Rerun "
            f"write nothing; unset RERUN to write {str(p)!r}"
        )
    room = _room_for(p)
    if room is not None:
        raise RecordingError(
            f"{what}: cannot write {str(p)!r}: {room}, below the {MIN_RECORDING_BYTES >> 10} KiB "
            "a recording needs at least (Rerun writes its first 50 KiB at once, and waits "
            "forever if that write fails)"
        )
    return p


MIN_RECORDING_BYTES = 1 << 20
"""Room a recording needs before it starts (the file-size limit, the free disk space)."""


def _room_for(p: Path) -> str | None:
    """Say why there is no room for :data:`MIN_RECORDING_BYTES` at ``p``, or None."""
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    if soft != resource.RLIM_INFINITY and soft < MIN_RECORDING_BYTES:
        return f"the file-size limit is ulimit -f {soft // 1024} ({soft} bytes)"
    folder = p.parent if str(p.parent) else Path(".")
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        st = os.statvfs(folder)
    except OSError:
        return None
    free = st.f_bavail * st.f_frsize
    if free < MIN_RECORDING_BYTES:
        return f"the file system of {str(folder)!r} has {free >> 10} KiB free"
    return None


def rerun_disabled_by_environment() -> bool:
    """Whether the ``RERUN`` environment variable turns Rerun off (``off``, ``0``, ``false``)."""
    return os.environ.get("RERUN", "").strip().lower() in {"0", "off", "false", "no"}


@contextlib.contextmanager
def open_recording(
    path: str | Path,
    blueprint: rrb.Blueprint | None = None,
    what: str = "--record",
    staged: Staged | None = None,
) -> Iterator[rr.RecordingStream]:
    """Open a Rerun file stream that becomes ``path`` only when the block ends normally.

    The stream writes to a hidden temporary file beside ``path``, ``.NAME.rrd.OWNER.XXXX.part``
    (a :class:`darepro.outputs.Staged` file, locked by this process: another run never takes
    it for a killed run's leftover); on success it is flushed, closed and renamed to
    ``path``, on any exception it is removed, so a file named ``path`` is always complete. A
    process killed outright leaves at most the ``.part`` file, which the next run of the
    same recording removes. With ``staged`` (a file :func:`darepro.outputs.claim` staged when
    the run began) the stream writes there and the caller renames it
    (:func:`darepro.outputs.commit_together`).

    Raises
    ------
    RecordingError
        For a bad path, when ``RERUN=off`` in the environment would make Rerun silently
        write nothing, or when Rerun could not write the file (a full disk, ``ulimit -f``:
        the message names the limit; the previous recording stays as it was).

    """
    p = check_record_path(path, what)
    own = staged is None
    part = staged if staged is not None else Staged(p, what, suffix=".part")
    stream = rr.RecordingStream(APPLICATION_ID, send_properties=False)
    try:
        if not stream.is_enabled():  # type: ignore[misc]
            raise RecordingError(f"{what}: Rerun is disabled; cannot write {str(p)!r}")
        bp = blueprint if blueprint is not None else map_blueprint()
        stream.save(part.path, default_blueprint=bp)  # Rerun truncates the staged file
        yield stream
        try:
            stream.flush()
        except RuntimeError as exc:  # Rerun's file writer stopped: the write failed
            failure = _write_failure(part.path, exc)
            raise RecordingError(str(part.error("cannot write", failure))) from None
        stream.disconnect()
        if part.path.stat().st_size == 0:
            raise RecordingError(f"{what}: Rerun wrote nothing to {str(p)!r}")
        if own:
            part.commit()
    except BaseException:
        with contextlib.suppress(Exception):
            stream.disconnect()
        part.discard()
        raise


def _write_failure(path: Path, exc: RuntimeError) -> OSError:
    """Return the ``OSError`` that most likely stopped Rerun's file writer on ``path``.

    Rerun says only that its writer stopped; the file's size against ``ulimit -f``, and the
    free space of its file system, tell which limit it met.
    """
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    try:
        size = path.stat().st_size
        free = os.statvfs(path.parent).f_bavail * os.statvfs(path.parent).f_frsize
    except OSError:
        size, free = 0, 1 << 40
    if soft != resource.RLIM_INFINITY and size >= soft:
        return OSError(errno.EFBIG, "File too large")
    if free < 1 << 20:
        return OSError(errno.ENOSPC, "No space left on device")
    return OSError(errno.EIO, f"Rerun's file writer stopped ({exc})")


def record_episode(
    path: str | Path,
    episode: Episode,
    settings: RecordingConfig | None = None,
    observers: Iterable[Callable[[StepRecord], None]] = (),
    start_index: int | None = None,
    prediction_map: str | None = None,
    what: str = "--record",
    staged: Staged | None = None,
) -> EpisodeResult:
    """Run ``episode`` to the end, recording it to ``path`` (see :func:`open_recording`).

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` file to write; with ``settings.enabled`` false nothing is written.
    episode : Episode
        A fresh episode (not yet run).
    settings : RecordingConfig, optional
    observers : iterable of callables
        Further observers of every step (a progress bar, ...).
    start_index, prediction_map
        Stored in the recording's result metadata, as in ``result.json``.
    staged : Staged, optional
        Write into this staged file and leave the rename to the caller (see
        :func:`open_recording`); it is discarded when ``settings.enabled`` is false.

    Returns
    -------
    EpisodeResult

    """
    cfg = settings or RecordingConfig()
    obs = list(observers)
    if not cfg.enabled:
        if staged is not None:
            staged.discard()
        for record in episode.run():
            for o in obs:
                o(record)
        assert episode.result is not None
        return episode.result
    with open_recording(path, what=what, staged=staged) as stream:
        c = episode.config
        where = f"start {start_index}" if start_index is not None else f"cell {episode.start}"
        title = f"{c.planner.name} on {episode.world.walls.name}, {where}, seed {c.seed}"
        recorder = EpisodeRecorder(stream, episode.world, episode.start, c, cfg, title)
        for record in episode.run():
            recorder(record)
            for o in obs:
                o(record)
        res = episode.result
        assert res is not None
        doc = result_document(
            res, episode.world, episode.start, episode.config, start_index, prediction_map
        )
        recorder.finish(res, doc)
    return res
