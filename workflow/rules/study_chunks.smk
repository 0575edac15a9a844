"""The map study's jobs: one rule per chunk of maps of a family (darepro.study).

study_maps_{family}_{chunk} makes (or imports) the chunk's maps; study_episodes_{family}_{chunk}
runs one planner under one protocol on them, every start, in one process: its {run}
wildcard is PROTOCOL/PLANNER, restricted to the runs whose maps are exactly the chunk's (a
run on the first 25 maps has a last chunk of 5, study_episodes_{family}_2_5). Every rule is in
the group "study", which the SLURM profile sends out several connected parts to a job.
"""


def _map_rule(job):
    fam = STUDY.family(job.family)
    names = [m.name for m in job.maps]

    rule:
        name:
            f"study_maps_{job.family}_{job.chunk}"
        conda:
            "../envs/darepro.yaml"
        input:
            [m.path for m in job.maps if m.path is not None],
        output:
            info=[f"{SDIR}/{study_plan.info_path(job.family, n)}" for n in names],
            maps=[f"{SDIR}/{study_plan.map_path(job.family, n)}" for n in names],
            starts=[f"{SDIR}/{study_plan.starts_path(job.family, n)}" for n in names],
        log:
            f"{SDIR}/logs/maps/{job.family}/c{job.chunk}.log",
        group:
            "study"
        params:
            darepro=DAREPRO,
            family=job.family,
            source=study_plan.map_sources(fam, job.maps),
            out=lambda wc, output: str(Path(output.maps[0]).parent),
            starts=STUDY.starts,
        resources:
            mem_mb=math.ceil(SRES["memory_margin"] * SRES["map_mem_mb"]),
            runtime=study_resources.minutes(
                SRES["runtime_margin"] * SRES["map_cpu_s"] * len(job.maps)
            ),
        shell:
            "{params.darepro} study-maps --family {params.family} {params.source}"
            " --starts {params.starts} --out-dir {params.out:q} > {log:q} 2>&1"


def _episode_rule(family, chunk, maps, runs):
    names = [m.name for m in maps]

    rule:
        name:
            study_plan.episode_rule_name(STUDY, family, chunk, maps)
        conda:
            "../envs/darepro.yaml"
        input:
            maps=[f"{SDIR}/{study_plan.map_path(family, n)}" for n in names],
            starts=[f"{SDIR}/{study_plan.starts_path(family, n)}" for n in names],
            protocol=lambda wc: (
                []
                if wc.run.split("/")[0] == study_plan.PAPER
                else os.path.relpath(study_plan.protocol_file(wc.run.split("/")[0], ROOT))
            ),
        output:
            cost=f"{SDIR}/jobs/{family}/{{run}}/c{chunk}.json",
            results=[
                f"{SDIR}/episodes/{family}/{{run}}/{n}/s{k}/result.json"
                for n in names
                for k in STUDY_STARTS
            ],
            recordings=[
                f"{SDIR}/episodes/{family}/{{run}}/{n}/s{k}/recording.rrd"
                for n in names
                for k in STUDY_STARTS
            ]
            if STUDY.record
            else [],
        log:
            f"{SDIR}/logs/episodes/{family}/{{run}}/c{chunk}.log",
        wildcard_constraints:
            run="|".join(re.escape(r) for r in runs),
        group:
            "study"
        params:
            darepro=DAREPRO,
            protocol=lambda wc: wc.run.split("/")[0],
            planner=lambda wc: wc.run.split("/")[1],
            config=lambda wc, input: f"--config {_q(input.protocol)}" if input.protocol else "",
            record=f"--record --record-grid-every {STUDY.grid_every}" if STUDY.record else "",
            out=lambda wc, output: str(Path(output.results[0]).parents[2]),
            family=family,
            starts=STUDY.starts,
            seed=STUDY.seed,
        resources:
            mem_mb=lambda wc: study_resources.episode_job_memory(
                SRES, *wc.run.split("/"), STUDY.record, len(maps) * STUDY.starts
            ),
            runtime=lambda wc: study_resources.episode_job_runtime(
                SRES, *wc.run.split("/"), len(maps) * STUDY.starts
            ),
        shell:
            "{params.darepro} study-episodes --maps {input.maps:q} --planner {params.planner}"
            " --protocol {params.protocol} {params.config} --family {params.family}"
            " --starts {params.starts} --seed {params.seed} --out-dir {params.out:q}"
            " {params.record} --cost {output.cost:q} > {log:q} 2>&1"


for _job in STUDY.map_jobs():
    _map_rule(_job)

# one rule per (family, chunk, maps in the chunk); its runs are the protocol/planner pairs
# whose maps cover exactly those of the chunk
_chunks = {}
for _j in STUDY.episode_jobs():
    _chunks.setdefault((_j.family, _j.chunk, _j.maps), []).append(f"{_j.protocol_name}/{_j.planner}")
for (_family, _chunk, _maps), _runs in _chunks.items():
    _episode_rule(_family, _chunk, _maps, _runs)


