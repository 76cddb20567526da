# 100 random 3-D worlds flown by the quadrotor with both predictions, its limits in the safety
# level (thrust-to-weight 2, tilt 35 degrees): 200 runs; each row's robot_figures holds the
# run's tilt, thrust and rotor forces.
#   drake-gov campaign examples/campaigns/drones.yaml --workers 2 --out drones.parquet
name: drones
scenarios:
  - !RandomWorlds {count: 100, dim: 3, obstacles: [8, 16], robot_radius: [0.2, 0.3]}
robots:
  - {robot: !Quadrotor {}, predictions: [vandermonde, lyapunov]}
t_final: 300
