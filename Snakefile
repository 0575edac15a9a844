"""darepro: the whole reproduction of "Information Gain Is Not All You Need".

    snakemake --cores 2                      # everything, into results/
    snakemake --cores 2 results/tables/table1.md     # one table (only its episodes run)
    snakemake --configfile workflow/smoke.yaml --cores 2 --config results=.test-run/results

Results path scheme (under config["results"], default results/):

    maps/{env}_cluttered/{truth,prediction}_s{k}.csv    cluttered maps, one per start
    episodes/{truth}/{prediction}/{planner}/{variant}/s{k}/result.json, recording.rrd
    logs/...                                             one log per job
    summary/{experiment}.csv, summary/episodes.csv      episode tables (aggregate)
    tables/table1.{csv,md,tex}, table2.*, comparisons.*, baselines.*, episodes.csv (one row
        per episode), fig4_peaks.{csv,md} (read by the claim check on a fresh clone)
    figures/fig1_lambda, fig2_da_snapshot, fig3_maps, fig4_coverage, fig5_cp, table1_paper
        (.png, .pdf)
    REPORT.md, check.md

See src/darepro/experiments.py for what {truth}, {prediction} and {variant} mean; the rules
only call the darepro command line and hold no algorithm code.
"""

from pathlib import Path

from snakemake.utils import min_version

min_version("9.0")


# The defaults, found from this file so that any working directory (-d) works, and so that
# a lab's own Snakefile may include this one (darepro init-experiment); a LAB_CONFIG it
# names before the include is merged over them, and --configfile FILE and --config
# KEY=VALUE on top of both.
configfile: str(Path(workflow.current_basedir) / "workflow" / "config.yaml")
# the map study's defaults (its own target, `snakemake --cores 2 study`)
configfile: str(Path(workflow.current_basedir) / "workflow" / "study.yaml")


if "LAB_CONFIG" in globals():

    configfile: LAB_CONFIG


include: "workflow/rules/common.smk"
include: "workflow/rules/maps.smk"
include: "workflow/rules/episodes.smk"
include: "workflow/rules/baselines.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/user.smk"
include: "workflow/rules/ablation.smk"
include: "workflow/rules/study.smk"
include: "workflow/rules/study_chunks.smk"


# Besides the report, the target names every episode and the Fig. 2 state: results/ holds
# committed copies of the tables, figures and report, and Snakemake would take those as up
# to date in a fresh clone. Naming the (git-ignored) episodes makes a fresh clone run them,
# and everything computed from them is then redone.
rule all:
    input:
        f"{RESULTS}/REPORT.md",
        f"{RESULTS}/check.md",
        every_result(),
        f"{RESULTS}/fig2/state.npz",
