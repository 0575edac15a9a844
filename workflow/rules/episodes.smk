"""One job per canonical episode: darepro episode, with its recording."""

EPISODE = "episodes/{truth}/{prediction}/{planner}/{variant}/s{start}"


rule episode:
    conda:
        "../envs/darepro.yaml"
    input:
        truth=_truth_map,
        prediction=_prediction_map,
    output:
        result=f"{RESULTS}/{EPISODE}/result.json",
        recording=f"{RESULTS}/{EPISODE}/recording.rrd" if config["record"]["enabled"] else [],
    log:
        f"{RESULTS}/logs/{EPISODE}.log",
    params:
        darepro=DAREPRO,
        args=_episode_args,
    resources:
        mem_mb=2000,
        runtime=90,
    shell:
        "{params.darepro} episode --map {input.truth} {params.args} --quiet > {log} 2>&1"
