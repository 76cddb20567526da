# A 20 x 12 m warehouse: three shelving rows, and two carts (1.2 x 0.7 m) driving up and down the
# two middle aisles at 1 m/s, turning round at each end, where they cross the side aisles the
# robot takes (their paths known to it). The robot drives along the bottom aisle and up the right
# side aisle (about 80 s: the rest-speed condition keeps a certified robot near 0.35 m/s); the sampled-data governor certifies each update over a 2 s horizon
# (drake_gov/sliced_safety.py).
name: warehouse_traffic
robot_radius: 0.3
workspace: {lower: [0.0, 0.0], upper: [20.0, 12.0]}
obstacles:
  - !Box {lower: [4.0, 2.5], upper: [16.0, 3.5]}
  - !Box {lower: [4.0, 5.5], upper: [16.0, 6.5]}
  - !Box {lower: [4.0, 8.5], upper: [16.0, 9.5]}
path: [[1.5, 1.25], [18.5, 1.25], [18.5, 10.75]]
moving_obstacles:
  - !MovingPolygon {vertices: [[-0.6, -0.35], [0.6, -0.35], [0.6, 0.35], [-0.6, 0.35]], keyframes: [[5.0, 2.0, 4.5], [21.0, 18.0, 4.5], [23.0, 18.0, 4.5], [39.0, 2.0, 4.5], [41.0, 2.0, 4.5]], loop: true, name: cart 1}
  - !MovingPolygon {vertices: [[-0.6, -0.35], [0.6, -0.35], [0.6, 0.35], [-0.6, 0.35]], keyframes: [[-5.0, 18.0, 7.5], [11.0, 2.0, 7.5], [13.0, 2.0, 7.5], [29.0, 18.0, 7.5], [31.0, 18.0, 7.5]], loop: true, name: cart 2}
robot: {order: 1, prediction: vandermonde}
governor_gain: 20.0
governor: {period: 0.1, horizon: 2.0, slices: 10}
t_final: 150
