# The map study in a few minutes (tests, CI, and the SLURM check of .ci/run):
#   snakemake --cores 2 study --configfile workflow/study-smoke.yaml
# Merged over workflow/config.yaml and workflow/study.yaml: three generated mazes and the
# folder maps/study-example (a segment CSV without start locations and a map_server image),
# two starts, recording on.
results: .test-run/results
study:
  families:
    office: null
    cave: null
    maze: {generator: maze, maps: 3, first_seed: 1}
    lab: maps/study-example
  starts: 2
  runs:
    paper: {nf: all, da: all, ig: 2}
    public_code: {nf: 1, da: 1, ig: 1}
  maps_per_job: 2
  record: {enabled: true, grid_every: 16}
stats: {bootstrap_samples: 1000, bootstrap_seed: 0}
