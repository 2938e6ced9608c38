# A validation room (not used for tuning): 8 x 8 m, other textures, an L-shaped route with one
# concave corner (a right turn among left turns) around a crate. The route stays at least 1 m from
# the walls and 1 m from the objects. Units: metres and degrees.
type: pybullet
room: {size: [8.0, 8.0], wall_height: 2.6, texture_seed: 7}
objects:
  - {shape: box, position: [5.3, 5.3], size: [1.2, 1.2, 0.9], texture_seed: 71}      # a crate in the L's notch
  - {shape: cylinder, position: [0.6, 7.4], size: [0.5, 0.5, 1.8], texture_seed: 72} # a column, north-west corner
  - {shape: box, position: [7.65, 2.5], size: [0.5, 1.6, 1.9], texture_seed: 73}     # a cabinet on the east wall
  - {shape: box, position: [3.0, 0.3], size: [1.8, 0.4, 0.8], texture_seed: 74}      # a bench on the south wall
  - {shape: cylinder, position: [2.5, 4.5], size: [0.35, 0.35, 1.0], texture_seed: 75}  # a bin inside the L
outdoor: false
route:
  closed: true
  points: [[1.5, 1.5], [6.5, 1.5], [6.5, 3.5], [3.5, 3.5], [3.5, 6.5], [1.5, 6.5]]
start: [1.5, 1.5, 0.0]
robot: {file: koala.yaml, speed: 0.4, max_turn: 60.0}
camera: {width: 720, height: 96, views: 6, every: 2}
