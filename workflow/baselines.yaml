# The baselines table: NF, DA, IG beside the public code's TSP and IG-sqrt, c_p = inf, every
# planner at its defaults, Table I's statistics (60 episodes beyond the default 390):
#   snakemake --cores 2 --configfile workflow/baselines.yaml
# Merged over workflow/config.yaml; a smoke-sized run adds it to the smoke config:
#   snakemake --cores 2 --configfile workflow/smoke.yaml workflow/baselines.yaml \
#       --config 'baselines={envs: [maze], planners: [nf, da, ig, tsp, igsqrt]}'
baselines:
  envs: [office, cave, maze]
  planners: [nf, da, ig, tsp, igsqrt]
