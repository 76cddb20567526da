# BARN-like generated worlds seen only by a 4.5 m lidar, with a robot honest about its hardware:
# a double integrator limited to 2 m/s and 2 m/s^2 (a Jackal's acc_lim_x), an input disturbance
# of 0.1 m/s^2 (pushing at the bound towards the nearest obstacle) and 2 cm of
# localisation error, certified by the sampled-data governor at 20 Hz and BARN's governor gain
# (barn.GOVERNOR_GAIN: no governor_gains here). The PhD roots [-3, -6] make the margin small (the
# disturbance's reach wbar / k_0 = 0.1 / 18 m; 0.026 m in all, against 0.07 m at the paper's
# roots [-1, -2], listed second: 100% against 92% success and BARN metric 0.464 against 0.349 on
# these worlds; the limits keep either at 2 m/s and 2 m/s^2). Without `robust:` the same robots
# run with an exact model. Rows carry BARN's metric.
#   drake-gov campaign examples/campaigns/barn_honest.yaml --workers 2 --out barn_honest.parquet
name: barn_honest
scenarios:
  - !BarnLike {count: 50}
robots:
  - {robot: {order: 2, roots: [-3.0, -6.0], max_speed: 2.0, max_acceleration: 2.0}}
  - {robot: {order: 2, max_speed: 2.0, max_acceleration: 2.0}}
governor_periods: [0.05]
sensors: [{range: 4.5}]
robust: [{disturbance: 0.1, state_error: 0.02}]
t_final: 100
