$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  The map study (section study of the workflow config; defaults in workflow/study.yaml,
  rules workflow/rules/study.smk, design darepro.study).
type: object
additionalProperties: false
required: [families, starts, runs, resources]
properties:
  families:
    type: object
    minProperties: 1
    description: >
      name -> generated maps {generator, maps, first_seed}, a folder of map files (a path,
      or {path, resolution, unknown, min_obstacle_m2, close_gaps_m}), or null to leave a
      family of the defaults out
    propertyNames: {pattern: "^[a-z][a-z0-9]*$"}
    additionalProperties:
      oneOf:
        - type: "null"
        - type: string
          minLength: 1
          description: a folder of map files, relative to the working directory
        - type: object
          additionalProperties: false
          required: [generator, maps]
          properties:
            generator: {type: string, description: "an environment generator (darepro make-map)"}
            maps: {type: integer, minimum: 1, maximum: 100000}
            first_seed: {type: integer, minimum: 0, default: 1}
        - type: object
          additionalProperties: false
          required: [path]
          properties:
            path: {type: string, minLength: 1}
            resolution: {type: number, exclusiveMinimum: 0, description: "metres per pixel of bare images"}
            unknown: {enum: [wall, free]}
            min_obstacle_m2: {type: number, minimum: 0}
            close_gaps_m: {type: number, minimum: 0}
  starts:
    type: integer
    minimum: 1
    maximum: 10
    description: start locations 0 .. starts-1 of every map
  baseline:
    type: string
    default: nf
    description: the planner every other is compared with, map by map
  runs:
    type: object
    minProperties: 1
    description: >
      protocol (paper, or NAME for protocols/NAME.yaml) -> planner -> the number of maps of
      each family it runs on (the first ones), or all; a planner or a protocol set to null
      is left out (a later config file removes one of the defaults' runs so)
    propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
    additionalProperties:
      oneOf:
        - type: "null"
        - type: object
          minProperties: 1
          propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
          additionalProperties:
            oneOf:
              - {type: "null"}
              - {type: integer, minimum: 1}
              - {const: all}
  maps_per_job:
    type: integer
    minimum: 1
    maximum: 10000
    default: 10
    description: maps whose episodes (every start) one job runs, one after another
  seed:
    type: integer
    minimum: 0
    default: 0
    description: episode seed (first lidar ray angle)
  record:
    type: object
    additionalProperties: false
    description: a Rerun recording of every episode (docs, Recordings)
    properties:
      enabled: {type: boolean, default: false, description: "write recording.rrd beside each result"}
      grid_every: {type: integer, minimum: 1, default: 16, description: "log every K-th occupancy-grid change"}
    default: {enabled: false, grid_every: 16}
  resources:
    type: object
    additionalProperties: false
    description: >
      what a job asks a cluster for, from measured peaks (docs/benchmarks.md, The map study):
      runtime = runtime_margin x (startup + episodes x CPU s per episode), memory =
      memory_margin x peak address space (with recording, plus a share per episode)
    required: [episode_cpu_s, episode_mem_mb, record_mem_mb, record_mem_mb_per_episode,
               startup_cpu_s, map_cpu_s, map_mem_mb, report_cpu_s, report_mem_mb,
               runtime_margin, memory_margin]
    properties:
      episode_cpu_s: {$ref: "#/$defs/per_run"}
      episode_mem_mb: {$ref: "#/$defs/per_run"}
      record_mem_mb: {$ref: "#/$defs/per_run"}
      record_mem_mb_per_episode:
        {type: number, minimum: 0, description: "MB each recorded episode after a job's first adds"}
      startup_cpu_s: {type: number, minimum: 0, description: "CPU s a cluster job spends starting"}
      map_cpu_s: {type: number, exclusiveMinimum: 0, description: "CPU s to make one map and its info"}
      map_mem_mb: {type: number, exclusiveMinimum: 0, description: "peak MB of a map job"}
      report_cpu_s: {type: number, exclusiveMinimum: 0, description: "CPU s of the report"}
      report_mem_mb: {type: number, exclusiveMinimum: 0, description: "peak MB of the report"}
      runtime_margin: {type: number, minimum: 1, description: "runtime asked for / CPU measured"}
      memory_margin: {type: number, minimum: 1, description: "memory asked for / peak measured"}
$defs:
  per_run:
    type: object
    description: protocol -> planner -> a number; default -> default for any other
    required: [default]
    additionalProperties:
      type: object
      additionalProperties: {type: number, exclusiveMinimum: 0}
