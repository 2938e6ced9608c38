# A validation room (not used for tuning): 11 x 9 m with tall walls, its own textures, and an
# S-shaped closed route (two concave bends) around two objects. The route stays at least 1 m from
# the walls and 1 m from the objects. Units: metres and degrees.
type: pybullet
room: {size: [11.0, 9.0], wall_height: 3.0, texture_seed: 41}
objects:
  - {shape: box, position: [4.0, 5.5], size: [1.0, 1.0, 1.0], texture_seed: 411}       # a crate in the north notch
  - {shape: cylinder, position: [7.0, 3.5], size: [0.6, 0.6, 2.0], texture_seed: 412}  # a pillar in the south notch
  - {shape: box, position: [10.6, 7.0], size: [0.6, 2.0, 1.6], texture_seed: 413}      # shelves, east wall
  - {shape: box, position: [1.5, 8.7], size: [1.6, 0.4, 0.9], texture_seed: 414}       # a bench, north wall
outdoor: false
route:
  closed: true
  points: [[1.5, 1.5], [9.5, 1.5], [9.5, 7.5], [5.5, 7.5], [5.5, 4.5], [2.5, 4.0], [1.5, 4.5]]
start: [1.5, 1.5, 0.0]
robot: {file: koala.yaml, speed: 0.4, max_turn: 60.0}
camera: {width: 720, height: 96, views: 6, every: 2}
