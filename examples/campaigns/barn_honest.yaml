# BARN-like generated worlds seen only by a 4.5 m lidar, with a robot honest about its hardware:
# a double integrator limited to 2 m/s and 2 m/s^2 (a Jackal's acc_lim_x), an input disturbance
# of 0.1 m/s^2 (wheel slip, pushing at the bound towards the nearest obstacle) and 2 cm of
# localisation error, certified by the sampled-data governor at 20 Hz; beside the same robot with
# an exact model. Rows carry BARN's metric.
#   drake-gov campaign examples/campaigns/barn_honest.yaml --workers 2 --out barn_honest.parquet
name: barn_honest
scenarios:
  - !BarnLike {count: 50}
robots:
  - {robot: {order: 2, max_speed: 2.0, max_acceleration: 2.0}}
governor_periods: [0.05]
sensors: [{range: 4.5}]
robust: [{disturbance: 0.1, state_error: 0.02}]
t_final: 100
