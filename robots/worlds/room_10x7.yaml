# The paper's indoor room (Section V: "the experimented environment (~ 10 x 7 m)"): four walls with
# distinct textures, a few pieces of furniture, and a closed route (a rectangle-ish loop with a bend)
# that stays at least 1 m from the walls. Units: metres and degrees.
type: pybullet
room: {size: [10.0, 7.0], wall_height: 2.5, texture_seed: 3}
objects:
  - {shape: box, position: [4.6, 3.4], size: [1.6, 0.8, 0.75], texture_seed: 11}     # a table in the middle
  - {shape: box, position: [0.4, 3.5], size: [0.5, 1.8, 1.8], texture_seed: 12}     # a cupboard on the west wall
  - {shape: cylinder, position: [9.4, 0.6], size: [0.5, 0.5, 1.0], texture_seed: 13} # a bin in a corner
  - {shape: box, position: [7.0, 6.6], size: [1.2, 0.5, 1.2], texture_seed: 14, yaw: 0}  # a shelf, north wall
  - {shape: cylinder, position: [2.6, 6.4], size: [0.4, 0.4, 1.6], texture_seed: 15} # a column
outdoor: false
route:
  closed: true
  points: [[1.5, 1.5], [6.0, 1.2], [8.5, 1.6], [8.7, 4.0], [8.0, 5.5], [4.5, 5.6], [2.8, 4.6], [1.4, 5.2], [1.3, 3.0]]
start: [1.5, 1.5, -3.8]
robot: {file: koala.yaml, speed: 0.4, max_turn: 60.0}
camera: {width: 720, height: 96, views: 6, every: 2}   # ~25 ms of CPU per panorama
