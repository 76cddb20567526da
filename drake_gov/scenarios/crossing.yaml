# A 16 x 4 m hallway crossed by three people (moving obstacles whose paths the robot knows): each
# walks from 1 m below the hallway to 1 m above it, waits 4 s there and starts again from below.
# The sampled-data governor certifies each update over a 2 s horizon (drake_gov/sliced_safety.py).
name: crossing
robot_radius: 0.3
workspace: {lower: [0.0, 0.0], upper: [16.0, 4.0]}
path: [[1.0, 2.0], [15.0, 2.0]]
moving_obstacles:
  - !MovingDisc {radius: 0.3, keyframes: [[0.0, 4.0, -1.0], [6.0, 4.0, 5.0], [10.0, 4.0, 5.0]], loop: true, name: person 1}
  - !MovingDisc {radius: 0.3, keyframes: [[-2.93, 8.0, -1.0], [1.87, 8.0, 5.0], [5.87, 8.0, 5.0]], loop: true, name: person 2}
  - !MovingDisc {radius: 0.3, keyframes: [[-5.33, 12.0, -1.0], [-1.33, 12.0, 5.0], [2.67, 12.0, 5.0]], loop: true, name: person 3}
robot: {order: 1, prediction: vandermonde}
governor_gain: 20.0
governor: {period: 0.1, horizon: 2.0, slices: 10}
t_final: 120
