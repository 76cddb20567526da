# The 3-D safety campaign: 100 random 3-D worlds (10-25 obstacles, robot radius 0.1-0.4 m)
# x orders 1-4 x both predictions = 800 governed runs.
name: safety3d
scenarios:
  - !RandomWorlds {count: 100, dim: 3, obstacles: [10, 25], robot_radius: [0.1, 0.4]}
robots:
  - {orders: [1, 2, 3, 4], predictions: [lyapunov, vandermonde]}      # the integrator chain
t_final: 300
