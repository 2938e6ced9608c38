# The paper's outdoor experiment (Section V): a ~200 m loop (here 62 x 42 m with cut corners,
# 201 m) on a flat ground among distant buildings (textured boxes, 10-40 m beyond the route) and
# trees. No walls. room.size is the mapped area; the ground extends far beyond it. Metres, degrees.
type: pybullet
room: {size: [140.0, 120.0], texture_seed: 41}
outdoor: true
objects:
  # buildings to the south, north, west and east of the loop
  - {shape: box, position: [50.0, 18.0], size: [24.0, 12.0, 10.0], texture_seed: 51}
  - {shape: box, position: [85.0, 12.0], size: [18.0, 14.0, 16.0], texture_seed: 52}
  - {shape: box, position: [62.0, 104.0], size: [30.0, 10.0, 12.0], texture_seed: 53}
  - {shape: box, position: [98.0, 96.0], size: [14.0, 14.0, 20.0], texture_seed: 54, yaw: 20}
  - {shape: box, position: [16.0, 52.0], size: [10.0, 26.0, 9.0], texture_seed: 55}
  - {shape: box, position: [124.0, 64.0], size: [12.0, 20.0, 14.0], texture_seed: 56}
  - {shape: box, position: [22.0, 96.0], size: [16.0, 12.0, 7.0], texture_seed: 57, yaw: -15}
  - {shape: cylinder, position: [120.0, 24.0], size: [8.0, 8.0, 25.0], texture_seed: 58}  # a tower
  # trees, closer to the route
  - {shape: tree, position: [30.0, 30.0], size: [5.0, 5.0, 8.0], texture_seed: 61}
  - {shape: tree, position: [70.0, 30.0], size: [6.0, 6.0, 9.0], texture_seed: 62}
  - {shape: tree, position: [110.0, 45.0], size: [5.0, 5.0, 7.0], texture_seed: 63}
  - {shape: tree, position: [108.0, 78.0], size: [7.0, 7.0, 10.0], texture_seed: 64}
  - {shape: tree, position: [75.0, 90.0], size: [5.0, 5.0, 8.0], texture_seed: 65}
  - {shape: tree, position: [40.0, 90.0], size: [6.0, 6.0, 9.0], texture_seed: 66}
  - {shape: tree, position: [28.0, 70.0], size: [5.0, 5.0, 7.0], texture_seed: 67}
  - {shape: tree, position: [70.0, 60.0], size: [8.0, 8.0, 11.0], texture_seed: 68}   # inside the loop
route:
  closed: true
  points: [[42.0, 39.0], [98.0, 39.0], [101.0, 42.0], [101.0, 78.0], [98.0, 81.0], [42.0, 81.0], [39.0, 78.0], [39.0, 42.0]]
robot: {file: koala.yaml, speed: 0.4, max_turn: 60.0}
camera: {width: 720, height: 96, views: 6, every: 2, far: 400.0}
