# Send the workflow's jobs to a SLURM cluster (snakemake-executor-plugin-slurm):
#   snakemake study --profile workflow/profiles/slurm
# docs/workflow.md, "On a SLURM cluster", step by step.
executor: slurm
jobs: 100                 # SLURM jobs in the queue at once
latency-wait: 60          # seconds to wait for a job's outputs on a shared file system
retries: 1
# Job status from squeue, which every cluster has and which keeps a finished job for
# MinJobAge (300 s by default): with no accounting database, sacct (the plugin's default)
# answers "accounting storage is disabled" and the run would wait for ever. Where MinJobAge
# is shorter than three status intervals and sacct works, the plugin turns to sacct itself.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 10   # first check 10 s after a submission
# Account and partition: from the environment (SBATCH_ACCOUNT, SBATCH_PARTITION, the
# variables sbatch itself reads), or on the command line, which replaces this list:
#   --default-resources slurm_account=ACCOUNT slurm_partition=PARTITION
# Unset or empty: the plugin guesses the account and takes the default partition.
# Each rule sets its own runtime and memory (the study's from measured peaks:
# workflow/study.yaml, resources); these are for the rules that do not.
default-resources:
  slurm_account: "__import__('os').environ.get('SBATCH_ACCOUNT', '')"
  slurm_partition: "__import__('os').environ.get('SBATCH_PARTITION', '')"
  runtime: 60
  mem_mb: 2000
# Grouped jobs: the study's rules (rules/study.smk, group "study") make a connected part of
# the DAG per chunk of maps (the chunk's maps and every planner's episodes on them); each
# SLURM job takes 3 such parts and runs their jobs on 2 cores (--cores: the most cores a
# submitted job asks for), so that a few long SLURM jobs pay the queue, the status polling
# and Snakemake's start instead of many short ones.
cores: 2
group-components:
  study: 3
