study:
  families:
    office:
      generator: office
      maps: 20
      first_seed: 1
    cave:
      generator: cave
      maps: 20
      first_seed: 1
    maze:
      generator: maze
      maps: 20
      first_seed: 1
  starts: 2
  runs:
    paper:
      nf: all
      da: all
      ig: 6
    public_code:
      nf: 6
      da: 6
      ig: 6
  baseline: nf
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
        da: 7.5
        ig: 14.0
      default:
        default: 60.0
    episode_mem_mb:
      paper:
        nf: 280
        da: 280
        ig: 310
      public_code:
        nf: 280
        da: 280
        ig: 310
      default:
        default: 1000
    record_mem_mb:
      paper:
        nf: 400
        da: 450
        ig: 520
      public_code:
        nf: 420
        da: 450
        ig: 520
      default:
        default: 1500
    startup_cpu_s: 10.0
    map_cpu_s: 1.5
    map_mem_mb: 250
    report_cpu_s: 120.0
    report_mem_mb: 1000
    runtime_margin: 3.0
    memory_margin: 1.5
stats:
  bootstrap_samples: 10000
  bootstrap_seed: 0
