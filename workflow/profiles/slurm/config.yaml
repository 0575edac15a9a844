# Send the episodes to a SLURM cluster through snakemake-executor-plugin-slurm:
#   snakemake --profile workflow/profiles/slurm
# Set the account and partition for your cluster (or pass --default-resources ...).
executor: slurm
jobs: 200
latency-wait: 60
retries: 1
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
  runtime: 90        # minutes; an office episode takes under a minute on one core
  mem_mb: 2000
  cpus_per_task: 1
