# A validation room (not used for tuning): a long 12 x 6 m room with other textures and furniture
# along the walls, and an octagonal loop (long straights, two blunt ends). The route stays at
# least 1 m from the walls and 0.9 m from the objects. Units: metres and degrees.
type: pybullet
room: {size: [12.0, 6.0], wall_height: 2.4, texture_seed: 9}
objects:
  - {shape: box, position: [6.0, 3.0], size: [2.0, 0.8, 0.75], texture_seed: 91}     # a long table in the middle
  - {shape: cylinder, position: [11.5, 0.5], size: [0.5, 0.5, 1.2], texture_seed: 92} # a bin, south-east corner
  - {shape: box, position: [0.3, 3.0], size: [0.4, 1.6, 1.7], texture_seed: 93}      # a cupboard, west wall
  - {shape: box, position: [3.0, 5.75], size: [1.2, 0.4, 1.4], texture_seed: 94}     # a shelf, north wall
  - {shape: box, position: [9.0, 0.3], size: [1.0, 0.4, 0.9], texture_seed: 95, yaw: 0}  # a low chest, south wall
outdoor: false
route:
  closed: true
  points: [[1.5, 1.5], [6.0, 1.2], [10.5, 1.5], [10.8, 3.0], [10.5, 4.5], [6.0, 4.8], [1.5, 4.5], [1.2, 3.0]]
robot: {file: koala.yaml, speed: 0.4, max_turn: 60.0}
camera: {width: 720, height: 96, views: 6, every: 2}
