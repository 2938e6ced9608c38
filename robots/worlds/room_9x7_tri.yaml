# A validation room (not used for tuning): 9 x 7 m, its own textures, a triangular-ish loop with one
# sharp 110-degree corner and a long diagonal, a sofa and a plant. The route stays at least 1 m from
# the walls and 0.8 m from the objects. Units: metres and degrees.
type: pybullet
room: {size: [9.0, 7.0], wall_height: 2.5, texture_seed: 31}
objects:
  - {shape: box, position: [4.5, 0.45], size: [2.2, 0.7, 0.8], texture_seed: 311}      # a sofa on the south wall
  - {shape: cylinder, position: [8.4, 6.4], size: [0.6, 0.6, 1.4], texture_seed: 312}  # a plant pot, north-east
  - {shape: box, position: [0.35, 5.0], size: [0.5, 1.4, 2.0], texture_seed: 313}      # a wardrobe, west wall
  - {shape: box, position: [4.2, 3.2], size: [0.8, 0.8, 0.7], texture_seed: 314, yaw: 30}  # a low table, inside
outdoor: false
route:
  closed: true
  points: [[1.5, 1.5], [7.5, 1.5], [7.5, 3.0], [4.5, 5.8], [1.5, 5.5]]
start: [1.5, 1.5, 0.0]
robot: {file: koala.yaml, speed: 0.4, max_turn: 60.0}
camera: {width: 720, height: 96, views: 6, every: 2}
