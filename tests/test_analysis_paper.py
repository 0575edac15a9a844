"""The paper's values file: complete, every value with its source, and self-consistent."""

import math

import pytest

from darepro.analysis.paper import load_paper_values

PV = load_paper_values()


def test_table1_has_every_method_and_environment_with_a_line():
    for planner in ("nf", "da", "ig"):
        for env in PV.table1_environments:
            v = PV.table1(planner, env)
            assert v is not None and v.mean > 1000 and v.std > 0 and 640 < v.line < 665
    for planner in ("da", "ig"):
        for env in PV.table1_environments:
            assert PV.table1_delta(planner, env) is not None
    assert PV.table1_delta("nf", "office") is None


def test_table1_matches_the_percentages_in_the_text():
    # line 663: DA improves 16% over NF in the office, IG is 23% worse
    nf, da, ig = (PV.table1(p, "office").mean for p in ("nf", "da", "ig"))
    assert round(100 * (1 - da / nf)) in (16, 17)
    assert round(100 * (ig / nf - 1)) == 23


def test_table2_has_nine_distinct_rows_and_its_clean_nf_is_table1s():
    rows = {
        (p, e, q)
        for p in ("nf", "da", "ig")
        for e, q in (("clean", "clean"), ("cluttered", "clean"), ("cluttered", "cluttered"))
    }
    assert all(PV.table2(*r) is not None for r in rows)
    assert PV.table2("nf", "clean", "clean").mean == PV.table1("nf", "office").mean
    assert PV.table2("da", "clean", "clean").mean == PV.table1("da", "office").mean
    assert PV.table2_environment == "office"


def test_fig5_values_match_the_percentages_in_the_comment():
    # lines 732-733: NF -> DA c_p 0 ~ 8%, DA c_p 0 -> None ~ 8.5%
    nf = PV.fig5_nf.mean
    c0, inf = PV.fig5_da(0.0).mean, PV.fig5_da(math.inf).mean
    assert 100 * (1 - c0 / nf) == pytest.approx(8.0, abs=0.05)
    assert 100 * (1 - inf / c0) == pytest.approx(8.5, abs=0.05)
    assert [c for c, _ in PV.fig5_da_points] == [0, 5, 10, 20, 40, math.inf]
    assert PV.fig5_da(2.0) is None


def test_fig3_areas_and_boxes():
    assert PV.map_area("office") == (4755.0, (132.0, 44.0))
    assert PV.map_area("maze") == (1300.0, (49.0, 49.0))
    assert PV.map_area("nowhere") is None


def test_every_section_says_where_it_came_from():
    for section in ("table1", "table2", "fig5", "fig3"):
        assert PV.source(section)
    assert PV.notes("table2") and PV.notes("fig5")
