"""Shared definitions: the validated config, the darepro command, episode lists."""

import json
import os
import re
import shlex
import sys
from pathlib import Path

from snakemake.utils import validate

from darepro.experiments import CLUTTERED, EXPERIMENTS, all_episodes, episodes_for, parse_key
from darepro.experiments import PREDICTIONS
from darepro.sim.planners import file_reference, planner_names

ROOT = Path(workflow.current_basedir).parents[1]  # the repository, wherever the main Snakefile

# Before validate: a repeated key (two planner labels), an alias bomb, 2.0 for an integer,
# NaN or infinity would otherwise pass or hang it, and a misspelt key would print the whole
# schema (darepro.workflow_config). A mistake stops the workflow with one line, before any
# job starts.
from darepro.errors import DareproError
from darepro.workflow_config import check_workflow_config


def config_error(message):
    """Stop the workflow with one error line (no traceback, no schema dump)."""
    print(f"darepro: error: {message}", file=sys.stderr, flush=True)
    sys.exit(1)


# The config files in order of precedence, lowest first: the Snakefiles' configfile:
# directives (in order), then --configfile's files, which Snakemake merges over them.
_given = [str(f) for f in workflow.overwrite_configfiles]
_files = [f for f in map(str, workflow.configfiles) if f not in _given] + _given

try:
    check_workflow_config(
        config,
        _files,
        ROOT / "workflow" / "schemas" / "config.schema.yaml",
        ROOT / "workflow" / "schemas" / "user.schema.yaml",
    )
except DareproError as _exc:
    config_error(_exc)

validate(config, "../schemas/config.schema.yaml")  # fills in the schema's defaults
RESULTS = config["results"]
# relative to the working directory, like map_file(): no absolute path in the HTML report
DAREPRO = f"{shlex.quote(os.path.relpath(sys.executable))} -m darepro.cli"

# Memory a job of episodes asks for (SLURM --mem): a job records five episodes in one
# process, and the most such a job reached was 1,014 MB of address space (office, IG,
# under a limit) and 441 MB resident, so 1,300 MB fits either way a cluster counts memory
# (docs/workflow.md, Memory limits).
EPISODE_MEM_MB = 1300


# Planner names come from the registry (built-ins, entry points) and from the config's
# planner lists (module:function references); nothing here knows a planner.
PLANNERS = sorted(set(planner_names()) | {k.planner for k in all_episodes(config)})
for _p in PLANNERS:  # each job is a process of its own: it knows a file's names only by it
    if (_named := file_reference(_p)) is not None:
        config_error(
            f"planner {_p!r} is registered by the planner file {_named[0]}, which a job loads "
            f"only when it is named; expected {_named[1]} in the planner lists"
        )


wildcard_constraints:
    truth=r"[a-z0-9_]+",
    prediction="|".join(PREDICTIONS),
    planner="|".join(re.escape(p) for p in sorted(PLANNERS, key=len, reverse=True)),
    variant=r"[a-z0-9_.+-]+",
    start=r"\d+",
    env=r"[a-z0-9]+",
    role=r"truth|prediction",
    experiment="|".join(EXPERIMENTS),


def map_file(env):
    """Path of a clean map file of the config, relative to the working directory.

    Relative, so that the HTML report (which lists every job's input) holds no absolute path.
    """
    return os.path.relpath(ROOT / config["maps"][env])


def result_files(keys):
    return [f"{RESULTS}/{k.directory}/result.json" for k in keys]


def experiment_results(experiment):
    return result_files(episodes_for(config, experiment))


def every_result():
    return result_files(all_episodes(config))


# Episode directories, under RESULTS (darepro.experiments.EpisodeKey.directory without s{k}).
EPISODES = "episodes/{truth}/{prediction}/{planner}/{variant}"


def start_chunks():
    """The start locations in chunks of ``episodes_per_job`` (one job each)."""
    starts = list(range(config["starts"]))
    size = config["episodes_per_job"]
    return [starts[i : i + size] for i in range(0, len(starts), size)]


# Inputs and arguments of the episodes of one job, from their path (darepro.experiments):
# the job's starts share truth, prediction, planner and variant; paths that differ per start
# are passed to darepro episode as templates with {start}.


def _key(wc, start=0):
    """The (checked, canonical) episode key of the job's wildcards, for one start."""
    return parse_key(wc.truth, wc.prediction, wc.planner, wc.variant, start)


def _truth_map(wc, start):
    k = _key(wc)
    if k.truth.endswith(CLUTTERED):
        return f"{RESULTS}/maps/{k.truth}/truth_s{start}.csv"
    return map_file(k.truth)


def _prediction_map(wc, start):
    k = _key(wc)
    if k.prediction == "clean":
        return map_file(k.env)
    if k.prediction == "cluttered":
        return f"{RESULTS}/maps/{k.env}{CLUTTERED}/prediction_s{start}.csv"
    return None


def _truth_maps(wc, chunk):
    return sorted({_truth_map(wc, k) for k in chunk})


def _prediction_maps(wc, chunk):
    return sorted({p for k in chunk if (p := _prediction_map(wc, k)) is not None})


def _q(word):
    """Quote a path for the shell where it needs it (a template's {start} does not)."""
    return word if re.fullmatch(r"[\w@%+=:,./{}-]+", word) else shlex.quote(word)


def _episode_args(wc, chunk):
    k = _key(wc, chunk[0])
    template = "{start}"
    parts = dict(truth=wc.truth, prediction=wc.prediction, planner=wc.planner, variant=wc.variant)
    episode_dir = _q(f"{RESULTS}/{EPISODES.format(**parts)}")
    args = [f"--map {_q(_truth_map(wc, template))}", f"--planner {_q(k.planner)}"]
    args += [f"--start {','.join(map(str, chunk))}", f"--seed {config['seed']}"]
    args += [f"--set {key}={value}" for key, value in k.settings().items()]
    prediction = _prediction_map(wc, template)
    if prediction is not None:
        args.append(f"--prediction-map {_q(prediction)}")
    args += [f"--tag truth={k.truth}", f"--tag prediction={k.prediction}"]
    args.append(f"--tag start={template}")
    if config["record"]["enabled"]:
        args.append(f"--record {episode_dir}/s{template}/recording.rrd")
        args.append(f"--record-grid-every {config['record']['grid_every']}")
    args.append(f"--out {episode_dir}/s{template}")
    return " ".join(args)
