study:
  families:
    office:
      generator: office
      maps: 100
      first_seed: 1
    cave:
      generator: cave
      maps: 100
      first_seed: 1
    maze:
      generator: maze
      maps: 100
      first_seed: 1
  starts: 3
  baseline: nf
  runs:
    paper:
      nf: all
      da: all
      ig: 20
    public_code:
      nf: 20
      da: 20
      ig: 20
  maps_per_job: 10
  seed: 0
  record:
    enabled: false
    grid_every: 16
  resources:
    episode_cpu_s:
      paper:
        nf: 1.5
        da: 7.5
        ig: 6.0
      public_code:
        nf: 3.5
        da: 8.0
        ig: 15.0
      default:
        default: 60.0
    episode_mem_mb:
      paper:
        nf: 660
        da: 660
        ig: 680
      public_code:
        nf: 660
        da: 660
        ig: 680
      default:
        default: 1000
    record_mem_mb:
      paper:
        nf: 900
        da: 900
        ig: 960
      public_code:
        nf: 900
        da: 900
        ig: 960
      default:
        default: 1500
    record_mem_mb_per_episode: 20
    startup_cpu_s: 10.0
    map_cpu_s: 1.5
    map_mem_mb: 250
    report_cpu_s: 120.0
    report_mem_mb: 1000
    runtime_margin: 3.0
    memory_margin: 1.25
stats:
  bootstrap_samples: 10000
  bootstrap_seed: 0
