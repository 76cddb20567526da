# The moving-obstacle property campaign: random 2-D worlds with 2-4 people walking across the
# planned path (known paths) x orders 1-3, sampled-data governor at 10 Hz: 0 contacts of a
# moving robot is the claim (drake_gov/sliced_safety.py); struck-at-rest contacts are counted.
#   drake-gov campaign examples/campaigns/moving.yaml --out moving.parquet --workers 2
name: moving
scenarios:
  - !MovingWorlds {count: 300, obstacles: [6, 12], movers: [2, 4], speed: [0.5, 1.5]}
robots:
  - {orders: [1, 2, 3], predictions: [vandermonde]}
governor_gains: [8.0]
governor_periods: [0.1]
t_final: 90
