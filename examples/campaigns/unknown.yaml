# 50 random worlds navigated unknown: each world seen by a 4 m range sensor (360 degrees)
# and by a 3 m one, for a second-order chain and a unicycle.
#   drake-gov campaign examples/campaigns/unknown.yaml --workers 2 --out unknown.parquet
name: unknown
scenarios:
  - !RandomWorlds {count: 50, dim: 2, obstacles: [10, 20], robot_radius: [0.15, 0.3]}
robots:
  - {orders: [2], predictions: [vandermonde]}
  - {robot: !Unicycle {}, predictions: [icecream]}
sensors: [{range: 4.0}, {range: 3.0}]
t_final: 300
