"""Shared definitions: the validated config, the darepro command, episode lists."""

import json
import shlex
import sys
from pathlib import Path

from snakemake.utils import validate

from darepro.experiments import CLUTTERED, EXPERIMENTS, all_episodes, episodes_for, parse_key

validate(config, "../schemas/config.schema.yaml")

ROOT = Path(workflow.basedir)
RESULTS = config["results"]
DAREPRO = f"{shlex.quote(sys.executable)} -m darepro.cli"


wildcard_constraints:
    truth=r"[a-z0-9_]+",
    prediction=r"same|clean|cluttered",
    planner=r"nf|da|ig",
    variant=r"[a-z0-9_.+-]+",
    start=r"\d+",
    env=r"[a-z0-9]+",
    role=r"truth|prediction",
    experiment="|".join(EXPERIMENTS),


def map_file(env):
    """Absolute path of a clean map file of the config."""
    return str(ROOT / config["maps"][env])


def result_files(keys):
    return [f"{RESULTS}/{k.directory}/result.json" for k in keys]


def experiment_results(experiment):
    return result_files(episodes_for(config, experiment))


def every_result():
    return result_files(all_episodes(config))


# Inputs and arguments of one episode, from its path (see darepro.experiments).


def _key(wc):
    return parse_key(wc.truth, wc.prediction, wc.planner, wc.variant, wc.start)


def _truth_map(wc):
    k = _key(wc)
    if k.truth.endswith(CLUTTERED):
        return f"{RESULTS}/maps/{k.truth}/truth_s{k.start}.csv"
    return map_file(k.truth)


def _prediction_map(wc):
    k = _key(wc)
    if k.prediction == "clean":
        return [map_file(k.env)]
    if k.prediction == "cluttered":
        return [f"{RESULTS}/maps/{k.env}{CLUTTERED}/prediction_s{k.start}.csv"]
    return []


def _episode_args(wc, input, output):
    k = _key(wc)
    args = [f"--planner {k.planner}", f"--start {k.start}", f"--seed {config['seed']}"]
    args += [f"--set {key}={value}" for key, value in k.settings().items()]
    if input.prediction:
        args.append(f"--prediction-map {input.prediction[0]}")
    args += [f"--tag truth={k.truth}", f"--tag prediction={k.prediction}", f"--tag start={k.start}"]
    if config["record"]["enabled"]:
        args.append(f"--record {output.recording}")
        args.append(f"--record-grid-every {config['record']['grid_every']}")
    args.append(f"--out {Path(output.result).parent}")
    return " ".join(args)
