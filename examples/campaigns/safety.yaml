# The safety campaign: 1,000 random 2-D worlds (10-25 obstacles, robot radius 0.1-0.4 m)
# x orders 1-5 x both predictions = 10,000 governed runs.
#   drake-gov campaign examples/campaigns/safety.yaml --out safety.parquet [--resume]
#   drake-gov report safety.parquet --out safety-report
name: safety
scenarios:
  - !RandomWorlds {count: 1000, dim: 2, obstacles: [10, 25], robot_radius: [0.1, 0.4]}
robots:
  - {orders: [1, 2, 3, 4, 5], predictions: [lyapunov, vandermonde]}      # the integrator chain
t_final: 300
