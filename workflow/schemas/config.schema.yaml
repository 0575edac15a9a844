$schema: "https://json-schema.org/draft/2020-12/schema"
description: darepro workflow configuration (workflow/config.yaml)
type: object
additionalProperties: false
properties:
  user_experiment:
    type: object
    description: a user's own experiment, validated by user.schema.yaml (rules/user.smk)
  results:
    type: string
    default: results
    description: directory (relative to the working directory) receiving every output
  maps:
    type: object
    minProperties: 1
    additionalProperties:
      type: string
      pattern: "\\.csv$"
    propertyNames:
      pattern: "^[a-z][a-z0-9]*$"
  starts:
    type: integer
    minimum: 1
    maximum: 10
  episodes_per_job:
    type: integer
    minimum: 1
    maximum: 10
    description: start locations whose episodes one job runs, one after another
  seed:
    type: integer
    minimum: 0
  lambda_default:
    type: number
  ablation:
    type: object
    additionalProperties: false
    description: protocol ablation (workflow/rules/ablation.smk, its own target)
    properties:
      envs:
        type: array
        items: {type: string}
        minItems: 1
      starts: {type: integer, minimum: 1, maximum: 10}
    required: [envs, starts]
  record:
    type: object
    additionalProperties: false
    properties:
      enabled: {type: boolean}
      grid_every: {type: integer, minimum: 1}
    required: [enabled, grid_every]
  table1:
    type: object
    additionalProperties: false
    properties:
      envs:
        type: array
        items: {type: string}
        minItems: 1
    required: [envs]
  fig4:
    type: object
    additionalProperties: false
    properties:
      env: {type: string}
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
      planners: {$ref: "#/$defs/planners"}
    required: [envs, planners]
  fig1:
    type: object
    additionalProperties: false
    properties:
      env: {type: string}
      lambdas:
        type: array
        items: {type: number}
        minItems: 2
    required: [env, lambdas]
  fig5:
    type: object
    additionalProperties: false
    properties:
      env: {type: string}
      c_p:
        type: array
        items:
          anyOf:
            - {type: number, minimum: 0}
            - {type: string, enum: [inf]}
        minItems: 2
    required: [env, c_p]
  table2:
    type: object
    additionalProperties: false
    properties:
      env: {type: string}
      clutter_seed: {type: integer, minimum: 0}
    required: [env, clutter_seed]
  fig2:
    type: object
    additionalProperties: false
    properties:
      env: {type: string}
      start: {type: integer, minimum: 0}
      step: {type: integer, minimum: 0}
    required: [env, start, step]
  stats:
    type: object
    additionalProperties: false
    properties:
      bootstrap_samples: {type: integer, minimum: 100}
      bootstrap_seed: {type: integer, minimum: 0}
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
            name: {type: string}
            params: {type: object}
          required: [name]
required: [maps, starts, episodes_per_job, seed, lambda_default, record, table1, fig4, fig1, fig5, table2, fig2, stats]
