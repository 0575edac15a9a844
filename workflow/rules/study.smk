"""The map study (darepro.study): its own target, not part of `all`.

    snakemake --cores 2 study                                       # workflow/study.yaml
    snakemake --cores 2 study --configfile workflow/study-smoke.yaml   # a few minutes
    snakemake study --profile workflow/profiles/slurm               # on a SLURM cluster

Under RESULTS/study/ (darepro.study names every path): maps/{family}/{map}.csv,
.starts.csv, .info.json; episodes/{family}/{protocol}/{planner}/{map}/s{k}/result.json
(+ recording.rrd); jobs/... (each job's CPU time and memory); config.yaml (the effective
study config); then, from the report, design.yaml, tables/, figures/, STUDY.md, and
cost.csv, cost.md (throughput). Maps are made, and episodes run, `maps_per_job` maps to a
job: one rule per chunk of a family (rules/study_chunks.smk).
"""

import math

from darepro import study as study_plan
from darepro import study_resources
from darepro.config import load_yaml
from darepro.workflow_config import check_keys, check_numbers, check_schema

# as common.smk does for the whole config: a misspelt key, a float for an integer, NaN,
# infinity or a value of the wrong kind is one line naming the file, before any job starts
_study_schema = load_yaml(ROOT / "workflow" / "schemas" / "study.schema.yaml")
try:
    check_keys(config["study"], _study_schema, "study", _files, ("study",))
    check_numbers(config["study"], _study_schema, "study", _files, ("study",))
    check_schema(config["study"], _study_schema, "study", _files, ("study",))
except DareproError as _exc:
    config_error(_exc)
validate(config["study"], "../schemas/study.schema.yaml")  # fills in the schema's defaults
try:  # generators, planners, protocol files and folders as the jobs will use them
    STUDY = study_plan.study_design(config["study"], root=ROOT)
except DareproError as _exc:
    config_error(_exc)

SDIR = f"{RESULTS}/study"
SRES = config["study"]["resources"]
STUDY_STARTS = list(range(STUDY.starts))
STUDY_RESULTS = [f"{SDIR}/{p}" for p in study_plan.result_paths(STUDY)]
STUDY_INFOS = [
    f"{SDIR}/{study_plan.info_path(f.name, m.name)}" for f in STUDY.families for m in f.maps
]
STUDY_COSTS = [
    f"{SDIR}/{study_plan.job_cost_path(j.family, j.protocol_name, j.planner, j.chunk)}"
    for j in STUDY.episode_jobs()
]


rule study_config:
    output:
        f"{SDIR}/config.yaml",
    log:
        f"{SDIR}/logs/config.log",
    params:
        study=config["study"],
        stats=config["stats"],
    localrule: True
    run:
        # the section in the config's order (write-config would sort the families)
        import yaml
        from darepro.outputs import write_text_atomic

        doc = {"study": dict(params.study), "stats": dict(params.stats)}
        write_text_atomic(output[0], yaml.safe_dump(doc, sort_keys=False))


rule study_report:
    conda:
        "../envs/darepro.yaml"
    input:
        config=f"{SDIR}/config.yaml",
        maps=STUDY_INFOS,
        results=STUDY_RESULTS,
    output:
        design=f"{SDIR}/design.yaml",
        tables=[
            f"{SDIR}/tables/{t}.csv"
            for t in ("episodes", "maps", "map_info", "ratios", "connectivity")
        ],
        figures=[f"{SDIR}/figures/{f}.{s}" for f in ("ratios", "connectivity") for s in ("png", "pdf")],
        report=f"{SDIR}/STUDY.md",
    log:
        f"{SDIR}/logs/report.log",
    params:
        darepro=DAREPRO,
        sdir=lambda wc, output: str(Path(output[-1]).parent),
    resources:
        mem_mb=math.ceil(SRES["memory_margin"] * SRES["report_mem_mb"]),
        runtime=study_resources.minutes(SRES["runtime_margin"] * SRES["report_cpu_s"]),
    shell:
        "{params.darepro} study-report --config {input.config:q} --study-dir {params.sdir:q}"
        " --out {params.sdir:q} > {log:q} 2>&1"


rule study_cost:
    conda:
        "../envs/darepro.yaml"
    input:
        config=f"{SDIR}/config.yaml",
        costs=STUDY_COSTS,
    output:
        csv=f"{SDIR}/cost.csv",
        md=f"{SDIR}/cost.md",
    log:
        f"{SDIR}/logs/cost.log",
    params:
        darepro=DAREPRO,
        sdir=lambda wc, output: str(Path(output[-1]).parent),
    localrule: True
    shell:
        "{params.darepro} study-report --cost --config {input.config:q} --study-dir"
        " {params.sdir:q} --out {params.sdir:q} > {log:q} 2>&1"


# The target names the (git-ignored) episodes besides the report, as `all` does: results/
# holds committed copies of the study's tables, figures and report, which Snakemake would
# otherwise take as up to date in a fresh clone.
rule study:
    input:
        f"{SDIR}/STUDY.md",
        f"{SDIR}/cost.md",
        STUDY_RESULTS,
