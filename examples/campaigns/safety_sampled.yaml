# The safety campaign with the sampled-data governor at 20 Hz (integrator chains stepped exactly
# at the period): 1,000 random 2-D worlds x orders 1-5 x both predictions = 10,000 runs.
#   drake-gov campaign examples/campaigns/safety_sampled.yaml --out safety_sampled.parquet
name: safety_sampled
scenarios:
  - !RandomWorlds {count: 1000, dim: 2, obstacles: [10, 25], robot_radius: [0.1, 0.4]}
robots:
  - {orders: [1, 2, 3, 4, 5], predictions: [lyapunov, vandermonde]}      # the integrator chain
governor_periods: [0.05]
t_final: 300
