"""Episodes: darepro episode with its recording, ``episodes_per_job`` starts per job.

One rule per chunk of start locations (``episodes_0-4`` for starts 0 to 4, ...), so each
job runs the chunk's starts of one (truth, prediction, planner, variant) in one process,
one after another: the per-job cost of Snakemake and of starting Python is paid once per
chunk, not once per episode (docs/workflow.md).
"""

def _chunk_rule(chunk):
    starts = ",".join(map(str, chunk))
    name = f"episodes_{chunk[0]}-{chunk[-1]}" if len(chunk) > 1 else f"episodes_{chunk[0]}"

    rule:
        name:
            name
        conda:
            "../envs/darepro.yaml"
        input:
            truth=lambda wc: _truth_maps(wc, chunk),
            prediction=lambda wc: _prediction_maps(wc, chunk),
        output:
            result=[f"{RESULTS}/{EPISODES}/s{k}/result.json" for k in chunk],
            recording=(
                [f"{RESULTS}/{EPISODES}/s{k}/recording.rrd" for k in chunk]
                if config["record"]["enabled"]
                else []
            ),
        log:
            f"{RESULTS}/logs/{EPISODES}/s{chunk[0]}-{chunk[-1]}.log",
        params:
            darepro=DAREPRO,
            args=lambda wc: _episode_args(wc, chunk),
        resources:
            mem_mb=EPISODE_MEM_MB,
            runtime=lambda wc: 30 * len(chunk),
        shell:
            "{params.darepro} episode {params.args} --quiet > {log:q} 2>&1"


for _chunk in start_chunks():
    _chunk_rule(_chunk)
