# A warehouse for a drone, 20 x 12 x 6 m: three rows of shelving 4 m high with aisles between
# them, and a mezzanine (a slab at 2.8-3.1 m on two columns) over the far end. The path flies
# down an aisle, climbs past the shelves' ends and lands its goal above the mezzanine.
name: drone_warehouse
robot_radius: 0.25
workspace: {lower: [0.0, 0.0, 0.0], upper: [20.0, 12.0, 6.0]}
obstacles:
  - !Box {lower: [2.0, 2.0, 0.0], upper: [13.5, 3.0, 4.0]}
  - !Box {lower: [2.0, 5.0, 0.0], upper: [13.5, 6.0, 4.0]}
  - !Box {lower: [2.0, 8.0, 0.0], upper: [13.5, 9.0, 4.0]}
  - !Box {lower: [15.0, 0.0, 2.8], upper: [20.0, 12.0, 3.1]}
  - !Box {lower: [15.0, 2.8, 0.0], upper: [15.4, 3.2, 2.8]}
  - !Box {lower: [15.0, 8.8, 0.0], upper: [15.4, 9.2, 2.8]}
path: [[1.0, 1.0, 1.5], [1.0, 4.0, 1.5], [14.2, 4.0, 1.5], [14.2, 4.0, 4.6], [18.0, 10.5, 4.6]]
robot: !Quadrotor {prediction: vandermonde}
