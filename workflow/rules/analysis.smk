"""Aggregation, tables, figures, the report and the claim check."""


# The description on the first page of `snakemake --report`; every table and figure below
# has its caption in report/ (Jinja templates, as in the Snakemake workflow catalog).
report: "../report/workflow.rst"


rule effective_config:
    conda:
        "../envs/darepro.yaml"
    output:
        f"{RESULTS}/summary/config.yaml",
    log:
        f"{RESULTS}/logs/summary/config.log",
    params:
        darepro=DAREPRO,
        # the map study has its own config file (rules/study.smk): not the paper's
        config=lambda wc: shlex.quote(
            json.dumps({k: v for k, v in config.items() if k != "study"}, sort_keys=True)
        ),
    shell:
        "{params.darepro} write-config {params.config} --out {output:q} > {log:q} 2>&1"


rule aggregate_experiment:
    conda:
        "../envs/darepro.yaml"
    input:
        lambda wc: experiment_results(wc.experiment),
    output:
        f"{RESULTS}/summary/{{experiment}}.csv",
    log:
        f"{RESULTS}/logs/summary/{{experiment}}.log",
    params:
        darepro=DAREPRO,
    shell:
        "{params.darepro} aggregate {input:q} --out {output:q} > {log:q} 2>&1"


rule aggregate_all:
    conda:
        "../envs/darepro.yaml"
    input:
        every_result(),
    output:
        f"{RESULTS}/summary/episodes.csv",
    log:
        f"{RESULTS}/logs/summary/episodes.log",
    params:
        darepro=DAREPRO,
    shell:
        "{params.darepro} aggregate {input:q} --out {output:q} > {log:q} 2>&1"


rule table:
    conda:
        "../envs/darepro.yaml"
    input:
        episodes=f"{RESULTS}/summary/{{table}}.csv",
        config=f"{RESULTS}/summary/config.yaml",
    output:
        csv=report(
            f"{RESULTS}/tables/{{table}}.csv", caption="../report/table.rst", category="Tables"
        ),
        md=f"{RESULTS}/tables/{{table}}.md",
        tex=f"{RESULTS}/tables/{{table}}.tex",
    log:
        f"{RESULTS}/logs/tables/{{table}}.log",
    wildcard_constraints:
        table="table1|table2",
    params:
        darepro=DAREPRO,
        prefix=lambda wc, output: output.csv.removesuffix(".csv"),
    shell:
        "{params.darepro} make-table {wildcards.table} --episodes {input.episodes:q}"
        " --config {input.config:q} --out-prefix {params.prefix:q} > {log:q} 2>&1"


rule comparisons:
    conda:
        "../envs/darepro.yaml"
    input:
        episodes=f"{RESULTS}/summary/episodes.csv",
        config=f"{RESULTS}/summary/config.yaml",
    output:
        csv=report(
            f"{RESULTS}/tables/comparisons.csv",
            caption="../report/comparisons.rst",
            category="Tables",
        ),
        md=f"{RESULTS}/tables/comparisons.md",
        tex=f"{RESULTS}/tables/comparisons.tex",
    log:
        f"{RESULTS}/logs/tables/comparisons.log",
    params:
        darepro=DAREPRO,
        prefix=lambda wc, output: output.csv.removesuffix(".csv"),
    shell:
        "{params.darepro} make-table comparisons --episodes {input.episodes:q}"
        " --config {input.config:q} --out-prefix {params.prefix:q} > {log:q} 2>&1"


rule fig4_peaks:
    conda:
        "../envs/darepro.yaml"
    input:
        episodes=f"{RESULTS}/summary/fig4.csv",
        config=f"{RESULTS}/summary/config.yaml",
    output:
        csv=f"{RESULTS}/tables/fig4_peaks.csv",
        md=f"{RESULTS}/tables/fig4_peaks.md",
    log:
        f"{RESULTS}/logs/tables/fig4_peaks.log",
    params:
        darepro=DAREPRO,
        prefix=lambda wc, output: output.csv.removesuffix(".csv"),
    shell:
        # The claim check reads it where the result files are absent (a fresh clone).
        "{params.darepro} make-table fig4_peaks --episodes {input.episodes}"
        " --config {input.config} --out-prefix {params.prefix} > {log} 2>&1"


rule episode_table:
    conda:
        "../envs/darepro.yaml"
    input:
        f"{RESULTS}/summary/episodes.csv",
    output:
        f"{RESULTS}/tables/episodes.csv",
    log:
        f"{RESULTS}/logs/tables/episodes.log",
    shell:
        # The published copy of the episode table (results/summary/ is not committed).
        "cp {input:q} {output:q} > {log:q} 2>&1"


FIGURES = {"fig1": "fig1_lambda", "fig4": "fig4_coverage", "fig5": "fig5_cp"}

for _fig, _name in FIGURES.items():

    rule:
        name:
            f"figure_{_fig}"
        conda:
            "../envs/darepro.yaml"
        input:
            episodes=f"{RESULTS}/summary/{_fig}.csv",
            config=f"{RESULTS}/summary/config.yaml",
        output:
            png=report(
                f"{RESULTS}/figures/{_name}.png",
                caption=f"../report/{_name}.rst",
                category="Figures",
            ),
            pdf=f"{RESULTS}/figures/{_name}.pdf",
        log:
            f"{RESULTS}/logs/figures/{_name}.log",
        params:
            darepro=DAREPRO,
            fig=_fig,
        shell:
            "{params.darepro} make-figure {params.fig} --episodes {input.episodes:q}"
            " --config {input.config:q} --out {output.png:q} > {log:q} 2>&1"


rule fig2_state:
    conda:
        "../envs/darepro.yaml"
    input:
        lambda wc: map_file(config["fig2"]["env"]),
    output:
        f"{RESULTS}/fig2/state.npz",
    log:
        f"{RESULTS}/logs/fig2/state.log",
    params:
        darepro=DAREPRO,
        start=config["fig2"]["start"],
        step=config["fig2"]["step"],
        seed=config["seed"],
    shell:
        "{params.darepro} snapshot --map {input:q} --start {params.start} --step {params.step}"
        " --seed {params.seed} --out {output:q} > {log:q} 2>&1"


rule fig2:
    conda:
        "../envs/darepro.yaml"
    input:
        f"{RESULTS}/fig2/state.npz",
    output:
        png=report(
            f"{RESULTS}/figures/fig2_da_snapshot.png",
            caption="../report/fig2_da_snapshot.rst",
            category="Figures",
        ),
        pdf=f"{RESULTS}/figures/fig2_da_snapshot.pdf",
    log:
        f"{RESULTS}/logs/figures/fig2.log",
    params:
        darepro=DAREPRO,
    shell:
        "{params.darepro} make-figure fig2 --state {input:q} --out {output.png:q} > {log:q} 2>&1"


rule figure_table1:
    conda:
        "../envs/darepro.yaml"
    input:
        f"{RESULTS}/tables/table1.csv",
    output:
        png=report(
            f"{RESULTS}/figures/table1_paper.png",
            caption="../report/table1_paper.rst",
            category="Figures",
        ),
        pdf=f"{RESULTS}/figures/table1_paper.pdf",
    log:
        f"{RESULTS}/logs/figures/table1_paper.log",
    params:
        darepro=DAREPRO,
    shell:
        "{params.darepro} make-figure table1 --table {input} --out {output.png} > {log} 2>&1"


rule fig3:
    conda:
        "../envs/darepro.yaml"
    input:
        [map_file(env) for env in config["maps"]],
    output:
        png=report(
            f"{RESULTS}/figures/fig3_maps.png",
            caption="../report/fig3_maps.rst",
            category="Figures",
        ),
        pdf=f"{RESULTS}/figures/fig3_maps.pdf",
    log:
        f"{RESULTS}/logs/figures/fig3.log",
    params:
        darepro=DAREPRO,
    shell:
        "{params.darepro} fig-maps --maps {input:q} --out {output.png:q} > {log:q} 2>&1"


ARTIFACTS = [
    f"{RESULTS}/tables/table1.md",
    f"{RESULTS}/tables/table2.md",
    f"{RESULTS}/tables/comparisons.md",
    f"{RESULTS}/tables/episodes.csv",
    f"{RESULTS}/tables/fig4_peaks.csv",
    *[f"{RESULTS}/figures/{name}.png" for name in FIGURES.values()],
    f"{RESULTS}/figures/fig2_da_snapshot.png",
    f"{RESULTS}/figures/fig3_maps.png",
    f"{RESULTS}/figures/table1_paper.png",
    *BASELINE_ARTIFACTS,
]


rule report_md:
    conda:
        "../envs/darepro.yaml"
    input:
        ARTIFACTS,
        episodes=f"{RESULTS}/summary/episodes.csv",
        config=f"{RESULTS}/summary/config.yaml",
    output:
        f"{RESULTS}/REPORT.md",
    log:
        f"{RESULTS}/logs/report.log",
    params:
        darepro=DAREPRO,
        results=lambda wc, output: str(Path(output[0]).parent),
    shell:
        "{params.darepro} report --results {params.results:q} --config {input.config:q}"
        " --out {output:q} > {log:q} 2>&1"


rule check:
    conda:
        "../envs/darepro.yaml"
    input:
        ARTIFACTS,
        episodes=f"{RESULTS}/summary/episodes.csv",
        config=f"{RESULTS}/summary/config.yaml",
    output:
        f"{RESULTS}/check.md",
    log:
        f"{RESULTS}/logs/check.log",
    params:
        darepro=DAREPRO,
        results=lambda wc, output: str(Path(output[0]).parent),
    shell:
        # The verdict is in check.md and the report; a failed claim does not fail the run
        # (run `darepro check results` for a non-zero exit status).
        "{params.darepro} check {params.results:q} --config {input.config:q} --exit-zero"
        " --out {output:q} > {log:q} 2>&1"
