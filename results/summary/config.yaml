episodes_per_job: 5
fig1:
  env: office
  lambdas:
  - -4.0
  - -2.0
  - -1.0
  - 0.0
  - 1.0
  - 2.0
  - 4.0
  - 8.0
fig2:
  env: office
  start: 0
  step: 120
fig4:
  env: office
fig5:
  c_p:
  - 0
  - 2
  - 5
  - 10
  - 20
  - 40
  - inf
  env: office
lambda_default: 4.0
maps:
  cave: maps/cave.csv
  maze: maps/maze.csv
  office: maps/office.csv
record:
  enabled: true
  grid_every: 16
results: results
seed: 0
starts: 10
stats:
  bootstrap_samples: 10000
  bootstrap_seed: 0
table1:
  envs:
  - office
  - cave
  - maze
table2:
  clutter_seed: 0
  env: office
