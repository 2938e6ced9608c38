# A smaller room (6 x 5 m) with a pentagonal route (a house shape: one long diagonal), for quick runs.
# The route stays at least 1 m from the walls. Units: metres and degrees.
type: pybullet
room: {size: [6.0, 5.0], wall_height: 2.2, texture_seed: 21}
objects:
  - {shape: box, position: [3.0, 2.4], size: [0.8, 0.6, 0.9], texture_seed: 31}       # a crate inside the loop
  - {shape: cylinder, position: [5.5, 4.5], size: [0.4, 0.4, 1.4], texture_seed: 32}  # a pillar in a corner
  - {shape: box, position: [0.35, 1.0], size: [0.5, 1.2, 1.6], texture_seed: 33}      # a cupboard, west wall
outdoor: false
route:
  closed: true
  points: [[1.2, 1.2], [4.8, 1.2], [4.8, 2.8], [3.0, 3.9], [1.2, 3.0]]
robot: {file: koala.yaml, speed: 0.4, max_turn: 60.0}
camera: {width: 720, height: 96, views: 6, every: 2}
