"""The pages made from the code are up to date: the configuration reference, the switches.

``docs/configuration.md`` and the table of switches in ``docs/protocols.md`` are written by
``docs/generate.py`` from the configuration's field metadata and the rules' registry; a key,
rule or switch added without rerunning it fails here.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import sys
import typing
from pathlib import Path

from darepro.config import EpisodeConfig, config_field
from darepro.sim.planners import get_planner
from darepro.sim.rules.registry import RULES, SWITCHES, rule_named

ROOT = Path(__file__).resolve().parents[1]


def _generator():
    spec = importlib.util.spec_from_file_location("generate", ROOT / "docs" / "generate.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["generate"] = module
    spec.loader.exec_module(module)
    return module


def test_the_generated_pages_are_up_to_date():
    stale = [
        str(path.relative_to(ROOT))
        for path, text in _generator().pages().items()
        if path.read_text(encoding="utf-8") != text
    ]
    assert not stale, f"run .venv/bin/python docs/generate.py: {stale} differ"


def test_every_key_names_an_existing_rule_and_every_rule_its_keys():
    hints = typing.get_type_hints(EpisodeConfig)
    seen: dict[str, set[str]] = {}
    for section in dataclasses.fields(EpisodeConfig):
        cls = hints[section.name]
        if not dataclasses.is_dataclass(cls):
            continue
        for f in dataclasses.fields(cls):
            rule = f.metadata.get("rule", "")
            if rule:
                rule_named(rule)  # raises for a rule the registry does not know
                seen.setdefault(rule, set()).add(f"{section.name}.{f.name}")
    for r in RULES:
        assert seen.get(r.name) == set(r.keys), r.name
    assert all(f.metadata.get("rule") for f in dataclasses.fields(EpisodeConfig().protocol))
    switched = {n for s in SWITCHES for n in s.rules}
    assert switched | {r.name for r in RULES if r.follows} == {r.name for r in RULES}


def test_the_rules_planner_parameters_are_the_planners_own():
    ig = get_planner("ig").params_type
    fields = {f.name: f for f in dataclasses.fields(ig)}
    for r in RULES:
        for key, (paper, public) in r.planner_params.items():
            f = fields[key.split(".")[-1]]
            assert (f.default, f.metadata["public"], f.metadata["rule"]) == (paper, public, r.name)


def test_public_values_of_the_keys_are_the_public_code_profile():
    from darepro.config import load_episode_config, to_mapping

    profile = to_mapping(load_episode_config(ROOT / "protocols" / "public_code.yaml"))
    for r in RULES:
        for key, value in r.public().items():
            section, name = key.split(".")
            assert profile[section][name] == to_mapping(value), key
            assert config_field(key).metadata.get("rule") == r.name
