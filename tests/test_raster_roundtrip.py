"""Round trip: the office CSV rasterised to a map_server PGM at 0.05 m and read back."""

from __future__ import annotations

from pathlib import Path

import pytest

from darepro.config import EpisodeConfig
from darepro.sim.episode import Episode
from darepro.world import load_world
from darepro.world.mapfile import read_segments
from darepro.world.raster import walls_to_image, write_map_server
from darepro.world.starts import start_cells

OFFICE = Path(__file__).parent.parent / "maps" / "office.csv"


def d_t(world, cell) -> float:  # type: ignore[no-untyped-def]
    ep = Episode(world, cell, EpisodeConfig())
    for _ in ep.run():
        pass
    assert ep.result is not None and ep.result.termination == "no_reachable_frontier"
    return ep.result.d_T_m


@pytest.mark.slow
def test_office_pgm_round_trip_gives_the_same_nearest_frontier_distance(tmp_path: Path) -> None:
    img, origin = walls_to_image(read_segments(OFFICE), 0.05)
    write_map_server(tmp_path / "office.yaml", img, 0.05, origin)
    cfg = EpisodeConfig()
    csv_world = load_world(OFFICE, cfg.grid)
    pgm_world = load_world(tmp_path / "office.yaml", cfg.grid)
    assert pgm_world.interior_area_m2 == pytest.approx(csv_world.interior_area_m2, rel=0.03)
    starts = start_cells(csv_world, OFFICE)
    for k in range(3):
        xy = csv_world.frame.center_of(starts[k])
        cell = pgm_world.check_start(tuple(int(v) for v in pgm_world.frame.cell_of(xy)))
        a = d_t(csv_world, (int(starts[k][0]), int(starts[k][1])))
        b = d_t(pgm_world, cell)
        assert b == pytest.approx(a, rel=0.03), f"start {k}: CSV {a:.1f} m, PGM {b:.1f} m"
