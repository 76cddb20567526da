# The comparison campaign: the governor, the ECBF-QP filter and constant-speed tracking on
# 200 random 2-D worlds, integrator chains of order 2 to 4 (benchmarks/README.md, the README).
#   drake-gov compare examples/campaigns/compare.yaml --workers 2 --out compare.parquet --figure compare.png
name: compare
scenarios:
  - !RandomWorlds {count: 200, dim: 2, obstacles: [10, 25], robot_radius: [0.15, 0.3]}
robots:
  - {orders: [2, 3, 4]}
methods: [governor, cbf_qp, constant_speed]
baselines: {cbf_speed: 1.0}
t_final: 120
