# The small campaign CI runs: about 20 runs on a 2-worker LocalCluster.
#   drake-gov campaign examples/campaigns/ci.yaml --workers 2 --out ci.parquet
name: ci
scenarios:
  - cluttered
  - !RandomWorlds {seeds: [0, 1], dim: 2, obstacles: [8, 12], robot_radius: [0.15, 0.3]}
robots:
  - {orders: [1, 2, 3], predictions: [lyapunov, vandermonde]}      # the integrator chain
  - {robot: !Unicycle {}, predictions: [truncated_icecream]}
t_final: 300
