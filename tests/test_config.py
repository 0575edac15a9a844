import math

import pytest

from darepro.config import (
    EpisodeConfig,
    PlannerConfig,
    SensorConfig,
    from_mapping,
    load_episode_config,
    to_mapping,
)
from darepro.errors import ConfigError


def test_defaults_are_the_papers():
    c = EpisodeConfig()
    assert c.sensor.n_rays == 720
    assert c.sensor.max_range_m == 4.5
    assert c.grid.cell_size_m == 0.25
    assert c.prediction.window_m == 30.0
    assert math.isinf(c.prediction.c_p_cells)


def test_round_trip_through_plain_data():
    c = from_mapping(
        EpisodeConfig, {"seed": 4, "sensor": {"max_range_m": 6}, "prediction": {"c_p_cells": 5}}
    )
    data = to_mapping(c)
    assert data["prediction"]["c_p_cells"] == 5.0
    assert to_mapping(EpisodeConfig())["prediction"]["c_p_cells"] == "inf"
    assert from_mapping(EpisodeConfig, data) == c


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"sead": 1}, r"unknown key 'sead' \(did you mean 'seed'\?\); valid keys:"),
        ({"sensor": {"n_rays": 4}}, r"config\.sensor\.n_rays: 4 is out of range; expected >= 8"),
        (
            {"sensor": {"max_range_m": -1}},
            r"config\.sensor\.max_range_m: -1\.0 m is out of range; expected > 0",
        ),
        ({"sensor": {"n_rays": 7.5}}, r"n_rays: expected an integer, got 7\.5"),
        ({"seed": True}, r"seed: expected an integer, got True"),
        ({"grid": {"cell_size_m": "big"}}, r"cell_size_m: expected a number, got 'big'"),
        ({"prediction": {"c_p_cells": -2}}, r"c_p_cells: -2\.0 cells is out of range"),
        ({"sensor": 3}, r"config\.sensor: expected a mapping"),
        ({"planner": {"name": 3}}, r"config\.planner\.name: expected a planner name"),
        ({"planner": {"params": [1]}}, r"config\.planner\.params: expected a mapping"),
    ],
)
def test_bad_values_name_the_key(data, match):
    with pytest.raises(ConfigError, match=match):
        from_mapping(EpisodeConfig, data)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"planner": {"name": "nope"}}, r"unknown planner 'nope'"),
        ({"planner": {"name": "nf", "params": {"x": 1}}}, r"planner 'nf' takes no parameters"),
        (
            {"planner": {"name": "ig", "params": {"lambda": 1}}},
            r"c\.yaml\.planner\.params: unknown key 'lambda' \(did you mean 'lambda_m'\?\)",
        ),
        ({"planner": {"name": "ig", "params": {"gain": "best"}}}, r"'best' is not valid"),
    ],
)
def test_planner_params_are_checked_when_the_planner_is_resolved(data, match):
    from darepro.sim.planners import resolve_planner_config

    c = from_mapping(EpisodeConfig, data)  # plain data: no planner needed to read a config
    with pytest.raises(ConfigError, match=match):
        resolve_planner_config(c, "c.yaml")


def test_resolving_fills_in_the_planners_defaults():
    from darepro.sim.planners import resolve_planner_config
    from darepro.sim.planners.information_gain import InformationGainParams

    c = from_mapping(EpisodeConfig, {"planner": {"name": "ig", "params": {"lambda_m": 2}}})
    assert c.planner.params == {"lambda_m": 2}
    r = resolve_planner_config(c)
    assert r.planner.params == InformationGainParams(lambda_m=2.0)
    assert to_mapping(r)["planner"]["params"]["gain"] == "naive"


def test_reading_a_config_imports_no_planner(tmp_path):
    import subprocess
    import sys

    p = tmp_path / "c.yaml"
    p.write_text("planner:\n  name: ig\n  params:\n    lambda_m: 2\n")
    code = (
        "import sys; from darepro.config import load_episode_config; "
        f"c = load_episode_config({str(p)!r}); "
        "bad = [m for m in ('darepro.sim.planners', 'numba') if m in sys.modules]; "
        "print(c.planner.params, bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "{'lambda_m': 2} []"


def test_yaml_is_loaded_safely_and_validated(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("seed: 3\nprediction:\n  c_p_cells: .inf\nplanner:\n  name: nf\n")
    c = load_episode_config(p)
    assert c.seed == 3 and math.isinf(c.prediction.c_p_cells) and c.planner == PlannerConfig("nf")
    p.write_text("seed: !!python/object/apply:os.system ['echo hi']\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_episode_config(p)
    p.write_text("seed: [1, 2\n")
    with pytest.raises(ConfigError, match=r"c\.yaml:\d+: not valid YAML"):
        load_episode_config(p)


def test_overrides_replace_file_values(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("seed: 3\nsensor:\n  n_rays: 360\n")
    c = load_episode_config(p, seed=9, sensor={"max_range_m": 5.0})
    assert c.seed == 9 and c.sensor == SensorConfig(n_rays=360, max_range_m=5.0)


def test_configs_are_frozen():
    with pytest.raises(AttributeError):
        EpisodeConfig().seed = 2  # type: ignore[misc]


def test_switching_planner_drops_the_old_planners_section(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("planner:\n  name: test-params\n  params:\n    k: 3\n")
    # A different planner name replaces the section (its params belong to the old planner).
    c = load_episode_config(p, planner={"name": "nf"})
    assert c.planner == PlannerConfig("nf")


@pytest.mark.parametrize(("text", "value"), [("1e-1", 0.1), ("2.5e-1", 0.25), ("5E-2", 0.05)])
def test_exponent_numbers_without_a_dot_or_sign_are_numbers_in_files_and_set(tmp_path, text, value):
    """YAML 1.1 reads ``1e-1`` as a string; a config says what YAML 1.2 and users mean."""
    from darepro.config import apply_sets

    p = tmp_path / "c.yaml"
    p.write_text(f"grid: {{cell_size_m: {text}}}\n")
    assert load_episode_config(p).grid.cell_size_m == value
    assert apply_sets(EpisodeConfig(), [f"grid.cell_size_m={text}"]).grid.cell_size_m == value
