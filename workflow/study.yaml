# The map study (snakemake --cores 2 study): is distance advantage shorter than nearest
# frontier map after map, and does its gain grow with the map's connectivity? Loaded after
# workflow/config.yaml; a --configfile is merged on top (mappings merge, lists replace; a
# family, a protocol or a planner set to null is left out). Validated against schemas/study.schema.yaml; the design
# is darepro.study, the rules workflow/rules/study.smk, the results RESULTS/study/.
#
# Sized from measured CPU time per episode (benchmarks/bench_study.py, docs/benchmarks.md
# "The map study"): about 6,900 CPU seconds; from a fresh clone it ran in 66 minutes on 2 cores.
study:
  families:                 # name -> generated maps, or a folder of map files (docs/workflow.md)
    office: {generator: office, maps: 100, first_seed: 1}   # seeds 1..100; seed 0 is maps/office.csv
    cave: {generator: cave, maps: 100, first_seed: 1}
    maze: {generator: maze, maps: 100, first_seed: 1}
  starts: 3                 # start locations 0..2 of every map
  baseline: nf              # every planner is compared with NF on the same map and protocol
  runs:                     # protocol -> planner -> maps of each family (the first N, or all)
    paper: {nf: all, da: all, ig: 20}          # the paper protocol: darepro's defaults
    public_code: {nf: 20, da: 20, ig: 20}      # protocols/public_code.yaml
  maps_per_job: 10          # maps whose episodes one job runs (Snakemake and Python start once)
  seed: 0                   # episode seed (first lidar ray angle)
  record:                   # a Rerun recording per episode: rerun a study episode with it on
    enabled: false
    grid_every: 16
  resources:                # what a cluster job asks for (docs/benchmarks.md, "The map study")
    episode_cpu_s:          # CPU seconds of the slowest episode measured, recording on or off
      paper: {nf: 1.5, da: 7.5, ig: 6.0}
      public_code: {nf: 3.5, da: 8.0, ig: 15.0}
      default: {default: 60.0}               # any other protocol or planner
    episode_mem_mb:         # peak address space of a job, recording off (at least its resident peak)
      paper: {nf: 660, da: 660, ig: 680}
      public_code: {nf: 660, da: 660, ig: 680}
      default: {default: 1000}
    record_mem_mb:          # the same with recording on, under a limit (docs/workflow.md, Memory limits)
      paper: {nf: 900, da: 900, ig: 960}
      public_code: {nf: 900, da: 900, ig: 960}
      default: {default: 1500}
    record_mem_mb_per_episode: 20   # each recorded episode after the first keeps about this much
    startup_cpu_s: 10.0     # a cluster job's Snakemake and Python start
    map_cpu_s: 1.5          # making one map and its info
    map_mem_mb: 250
    report_cpu_s: 120.0
    report_mem_mb: 1000
    runtime_margin: 3.0     # runtime = margin x (startup + episodes x CPU s per episode)
    memory_margin: 1.25     # memory = margin x peak
