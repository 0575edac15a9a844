"""The protocol ablation (docs, "Protocols and the ablation"): its own target, not part of `all`.

    snakemake --cores 2 ablation                          # office, 10 starts (config.yaml)
    snakemake --cores 2 ablation --configfile workflow/smoke.yaml   # maze, 2 starts

For every environment of config["ablation"]["envs"], NF, DA and IG run from the first
config["ablation"]["starts"] start locations under the paper protocol, the public-code
protocol (protocols/public_code.yaml), and each single switch on or off
(darepro.analysis.ablation). One job per (environment, planner, protocol) runs its starts
one after another; protocols that cannot differ for a planner share their episodes.
"""

# imported as a module: other rule files share this global namespace (user.smk has its own
# episode_args)
from darepro.analysis import ablation as ablation_plan

ABLATION = f"{RESULTS}/ablation/episodes"
ABLATION_STARTS = list(range(config["ablation"]["starts"]))
ABLATION_RESULTS = [
    f"{ABLATION}/{env}/{planner}/{sig}/s{k}/result.json"
    for env, planner, sig in ablation_plan.jobs(config["ablation"]["envs"])
    for k in ABLATION_STARTS
]


wildcard_constraints:
    sig=r"paper|[a-z]+(-[a-z]+)*",


rule ablation_episodes:
    conda:
        "../envs/darepro.yaml"
    input:
        lambda wc: map_file(wc.env),
    output:
        [f"{ABLATION}/{{env}}/{{planner}}/{{sig}}/s{k}/result.json" for k in ABLATION_STARTS],
    log:
        f"{RESULTS}/logs/ablation/{{env}}/{{planner}}/{{sig}}.log",
    params:
        darepro=DAREPRO,
        args=lambda wc, input: " ".join(
            shlex.quote(a)
            for a in ablation_plan.episode_args(
                str(input[0]),
                wc.planner,
                wc.sig,
                ABLATION_STARTS,
                f"{ABLATION}/{wc.env}/{wc.planner}/{wc.sig}/s{{start}}",
            )
        ),
    resources:
        mem_mb=EPISODE_MEM_MB,
        runtime=lambda wc: 60 * len(ABLATION_STARTS),
    shell:
        "{params.darepro} episode {params.args} --quiet > {log:q} 2>&1"


# The target names the (git-ignored) episodes besides the tables, as `all` does: results/
# holds committed copies of the ablation's tables, figure and report, which Snakemake would
# otherwise take as up to date in a fresh clone.
rule ablation:
    input:
        f"{RESULTS}/ABLATION.md",
        ABLATION_RESULTS,


rule ablation_tables:
    conda:
        "../envs/darepro.yaml"
    input:
        ABLATION_RESULTS,
    output:
        csv=f"{RESULTS}/tables/ablation.csv",
        md=f"{RESULTS}/tables/ablation.md",
        figure=f"{RESULTS}/figures/ablation.png",
        report=f"{RESULTS}/ABLATION.md",
    log:
        f"{RESULTS}/logs/ablation/table.log",
    params:
        darepro=DAREPRO,
        envs=",".join(config["ablation"]["envs"]),
        starts=config["ablation"]["starts"],
        samples=config["stats"]["bootstrap_samples"],
        seed=config["stats"]["bootstrap_seed"],
        # ABLATION: the input's ENV/PLANNER/PROTOCOL/sK/result.json, five levels up
        episodes=lambda wc, input: str(Path(input[0]).parents[4]),
        prefix=lambda wc, output: output.csv.removesuffix(".csv"),
    shell:
        "{params.darepro} ablation --episodes {params.episodes:q} --envs {params.envs}"
        " --starts {params.starts} --out-prefix {params.prefix:q} --figure {output.figure:q}"
        " --report {output.report:q} --bootstrap-samples {params.samples}"
        " --bootstrap-seed {params.seed} > {log:q} 2>&1"
