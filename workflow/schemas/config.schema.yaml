$schema: "https://json-schema.org/draft/2020-12/schema"
description: darepro workflow configuration (workflow/config.yaml)
type: object
additionalProperties: false
properties:
  user_experiment:
    type: object
    description: a user's own experiment, validated by user.schema.yaml (rules/user.smk)
  study:
    type: object
    description: the map study, validated by study.schema.yaml (rules/study.smk, study.yaml)
  results:
    type: string
    default: results
    description: directory (relative to the working directory) receiving every output
  maps:
    type: object
    minProperties: 1
    description: environments, name -> wall-segment CSV (its NAME.starts.csv beside it)
    additionalProperties:
      type: string
      pattern: "\\.csv$"
      description: the map file, relative to the working directory
    propertyNames:
      pattern: "^[a-z][a-z0-9]*$"
  starts:
    type: integer
    minimum: 1
    maximum: 10
    description: start locations 0 .. starts-1 of each map (the paper's 10)
  episodes_per_job:
    type: integer
    minimum: 1
    maximum: 10
    description: start locations whose episodes one job runs, one after another
  seed:
    type: integer
    minimum: 0
    description: episode seed (first lidar ray angle), the same for every episode
  lambda_default:
    type: number
    description: IG's gain affinity (metres) of Table I, Fig. 4, Fig. 5 and Table II
  ablation:
    type: object
    additionalProperties: false
    description: protocol ablation (workflow/rules/ablation.smk, its own target)
    properties:
      envs:
        type: array
        items: {type: string}
        minItems: 1
        description: the maps (names of maps) the ablation runs on
      starts:
        type: integer
        minimum: 1
        maximum: 10
        description: its episodes start from start locations 0 .. starts-1
    required: [envs, starts]
  record:
    type: object
    additionalProperties: false
    description: the Rerun recording written beside every episode's result
    properties:
      enabled: {type: boolean, description: "whether each episode writes recording.rrd"}
      grid_every:
        type: integer
        minimum: 1
        description: log the occupancy grid at every K-th step that changed the map
    required: [enabled, grid_every]
  table1:
    type: object
    additionalProperties: false
    description: Table I and Fig. 4's episodes, NF, DA and IG at c_p = inf
    properties:
      envs:
        type: array
        items: {type: string}
        minItems: 1
        description: the maps of Table I, in its column order
    required: [envs]
  fig4:
    type: object
    additionalProperties: false
    description: Fig. 4, the coverage and frontier curves
    properties:
      env: {type: string, description: "the map of the figure"}
      planners: {$ref: "#/$defs/planners"}
    required: [env]
  baselines:
    type: object
    additionalProperties: false
    description: the baselines table (Table I's statistics); every planner at its defaults
    properties:
      envs:
        type: array
        items: {type: string}
        minItems: 1
        description: the maps of the baselines table
      planners: {$ref: "#/$defs/planners"}
    required: [envs, planners]
  fig1:
    type: object
    additionalProperties: false
    description: Fig. 1, d_T against lambda, IG with the naive (c_p = 0) and the true gain
    properties:
      env: {type: string, description: "the map of the figure"}
      lambdas:
        type: array
        items: {type: number}
        minItems: 2
        description: the lambdas (metres) of its points; 0 is nearest frontier
    required: [env, lambdas]
  fig5:
    type: object
    additionalProperties: false
    description: Fig. 5, d_T against the prediction range c_p, DA and IG; NF for reference
    properties:
      env: {type: string, description: "the map of the figure"}
      c_p:
        type: array
        items:
          anyOf:
            - {type: number, minimum: 0}
            - {type: string, enum: [inf]}
        minItems: 2
        description: the prediction ranges (cells) of its points; inf is the whole window
    required: [env, c_p]
  table2:
    type: object
    additionalProperties: false
    description: Table II, clutter in the truth and in the prediction map
    properties:
      env: {type: string, description: "the map of the table"}
      clutter_seed:
        type: integer
        minimum: 0
        description: the base seed of the cluttered maps (one per start location and role)
    required: [env, clutter_seed]
  fig2:
    type: object
    additionalProperties: false
    description: Fig. 2, distance advantage's state at one plan early in an episode
    properties:
      env: {type: string, description: "the map of the figure"}
      start: {type: integer, minimum: 0, description: "the start location's index"}
      step: {type: integer, minimum: 0, description: "the snapshot's step: the first plan at or after it"}
    required: [env, start, step]
  stats:
    type: object
    additionalProperties: false
    description: the tables' paired bootstrap intervals
    properties:
      bootstrap_samples:
        type: integer
        minimum: 100
        description: bootstrap resamples of each 95% interval
      bootstrap_seed: {type: integer, minimum: 0, description: "seed of the resampling"}
    required: [bootstrap_samples, bootstrap_seed]
$defs:
  planners:
    type: array
    minItems: 1
    description: planner names, entry points, module:function references, or {name, params}
    items:
      anyOf:
        - {type: string}
        - type: object
          additionalProperties: false
          properties:
            name: {type: string, description: "a planner name or module:function reference"}
            params: {type: object, description: "the planner's parameters (planner.params)"}
          required: [name]
required: [maps, starts, episodes_per_job, seed, lambda_default, record, table1, fig4, fig1, fig5, table2, fig2, stats]
