"""The configuration reference page (``docs/configuration.md``), made from the config itself.

Every key of :class:`~darepro.config.EpisodeConfig` and of every built-in planner's
parameters, with its type, default, allowed values, the protocol rule it belongs to and
its documentation, all read from the fields' metadata (:func:`darepro.config.spec`); the
rules from their registry (:mod:`darepro.sim.rules.registry`). ``docs/generate.py``
writes the page and ``tests/test_docs_generated.py`` keeps it equal to what this module
makes, so a new key or rule appears there without a second list.
"""

from __future__ import annotations

import dataclasses
import typing

from darepro.config import EpisodeConfig, reference_table
from darepro.sim.planners import get_planner, planner_names
from darepro.sim.rules.registry import rules_table

HEADER = """# Configuration reference

<!-- Made by docs/generate.py from the configuration's field metadata; do not edit by hand
(tests/test_docs_generated.py checks that this page is up to date). -->

An episode's configuration is a YAML file (`darepro episode --config FILE`), `--set
KEY=VALUE` assignments by dotted key (applied last), or an `EpisodeConfig` in Python. Every
key below is validated where it is read: an unknown key, a value of the wrong type or out of
range is an error naming the key, the value and what was expected. Missing keys take their
defaults, which are the paper protocol's; `protocols/public_code.yaml` sets every key of
the authors' public code's protocol (the [protocols page](protocols.md)). Every
`result.json` embeds the whole configuration that made it.

## The rules of the protocol

The *rule* column of the tables below names the rule of the simulation protocol a key
belongs to; its variant, the paper's or the public code's, is chosen once per episode
(`darepro.sim.rules`). Keys without a rule are the same in both protocols.

"""

PLANNER_INTRO = """
## planner

`planner.name` is a registered planner (`darepro planners`; default `nf`) or a
`package.module:function` reference; `planner.params` holds its parameters, checked
against its parameter dataclass when the planner is loaded. The built-in planners'
parameters:
"""


def configuration_page() -> str:
    """Return the Markdown of ``docs/configuration.md``."""
    parts = [HEADER + rules_table() + "\n", "\n## Top level\n\n" + reference_table(EpisodeConfig)]
    hints = typing.get_type_hints(EpisodeConfig)
    for f in dataclasses.fields(EpisodeConfig):
        section: type = hints[f.name]
        if not dataclasses.is_dataclass(section) or f.name == "planner":
            continue
        doc = (section.__doc__ or "").strip().splitlines()[0]
        parts.append(f"\n## {f.name}\n\n{doc}\n\n" + reference_table(section, f.name))
    parts.append(PLANNER_INTRO)
    for name in planner_names(entry_points=False):
        spec = get_planner(name)
        if spec.params_type is None or spec.fn.__module__.split(".")[0] != "darepro":
            continue
        parts.append(
            f"\n### {name} ({spec.label})\n\n" + reference_table(spec.params_type, "planner.params")
        )
    return "\n".join(parts) + "\n"


__all__ = ["configuration_page"]
