$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  A user's own experiment (section user_experiment of a --configfile; docs, "Your own
  experiment"). Rules: workflow/rules/user.smk.
type: object
additionalProperties: false
required: [name, maps, planners, starts]
properties:
  name:
    type: string
    pattern: "^[a-z][a-z0-9_]*$"
    description: results go to RESULTS/user/NAME/
  maps:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [path]
      properties:
        path:
          type: string
          pattern: "\\.(csv|yaml|yml|pgm|png)$"
          description: relative to the working directory; a starts file NAME.starts.csv beside it is used
        resolution: {type: number, exclusiveMinimum: 0, description: "metres per pixel of a bare .pgm/.png"}
        origin:
          type: array
          items: {type: number}
          minItems: 3
          maxItems: 3
        unknown: {enum: [wall, free]}
        min_obstacle_m2: {type: number, minimum: 0}
        close_gaps_m: {type: number, minimum: 0}
        force_close_gaps: {type: boolean, description: "close them even if that removes more than 10% of the interior"}
        interior_at:
          type: array
          items: {type: number}
          minItems: 2
          maxItems: 2
  planners:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [name]
      properties:
        name: {type: string, description: "a registered planner (darepro planners)"}
        params: {type: object}
  baseline:
    type: string
    description: the planner label the others are compared with (default the first)
  starts:
    type: integer
    minimum: 1
    maximum: 10
  seed:
    type: integer
    minimum: 0
    default: 0
  settings:
    type: object
    description: episode settings by dotted key (as darepro episode --set), for every episode
