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
    description: the experiment's maps, label -> map file and its import options
    propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      description: one map (the options of darepro import-map for an image map)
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
          description: "[x, y, yaw] of a bare image's lower-left pixel: metres, radians"
        unknown: {enum: [wall, free], description: "unknown pixels are walls (default) or free"}
        min_obstacle_m2:
          type: number
          minimum: 0
          description: solid specks smaller than this are removed, square metres (0 keeps all)
        close_gaps_m:
          type: number
          minimum: 0
          description: gaps in the walls up to this width are closed, metres (0 closes none)
        force_close_gaps: {type: boolean, description: "close them even if that removes more than 10% of the interior"}
        interior_at:
          type: array
          items: {type: number}
          minItems: 2
          maxItems: 2
          description: "[x, y]: a point inside the interior, metres (default: the starts' region)"
  planners:
    type: object
    minProperties: 1
    description: the experiment's methods, label -> planner and its parameters
    propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      description: one method
      required: [name]
      properties:
        name: {type: string, description: "a registered planner (darepro planners)"}
        params: {type: object, description: "the planner's parameters (planner.params)"}
  baseline:
    type: string
    description: the planner label the others are compared with (default the first)
  starts:
    type: integer
    minimum: 1
    maximum: 10
    description: start locations 0 .. starts-1 of each map
  seed:
    type: integer
    minimum: 0
    default: 0
    description: episode seed (first lidar ray angle)
  settings:
    type: object
    description: episode settings by dotted key (as darepro episode --set), for every episode
