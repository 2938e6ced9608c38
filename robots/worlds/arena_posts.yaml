# A corridor 160 px wide (two walls of posts 25 px apart, at y = 120 and y = 280) with five posts
# in the way, all seen only within 60 px, for the obstacle-avoiding vehicle of
# scripts/examples/avoidance.yaml (it drives from the left end to the right end). Landmarks 0-4 are
# the obstacles, then the south wall, then the north wall. The route (the corridor's axis) is not
# used by the vehicle; a world file needs one.
type: arena2d
size: [600, 400]
landmarks:
  - [150, 210]
  - [250, 185]
  - [340, 215]
  - [430, 190]
  - [520, 210]
  # south wall, y = 120
  - [0, 120]
  - [25, 120]
  - [50, 120]
  - [75, 120]
  - [100, 120]
  - [125, 120]
  - [150, 120]
  - [175, 120]
  - [200, 120]
  - [225, 120]
  - [250, 120]
  - [275, 120]
  - [300, 120]
  - [325, 120]
  - [350, 120]
  - [375, 120]
  - [400, 120]
  - [425, 120]
  - [450, 120]
  - [475, 120]
  - [500, 120]
  - [525, 120]
  - [550, 120]
  - [575, 120]
  - [600, 120]
  # north wall, y = 280
  - [0, 280]
  - [25, 280]
  - [50, 280]
  - [75, 280]
  - [100, 280]
  - [125, 280]
  - [150, 280]
  - [175, 280]
  - [200, 280]
  - [225, 280]
  - [250, 280]
  - [275, 280]
  - [300, 280]
  - [325, 280]
  - [350, 280]
  - [375, 280]
  - [400, 280]
  - [425, 280]
  - [450, 280]
  - [475, 280]
  - [500, 280]
  - [525, 280]
  - [550, 280]
  - [575, 280]
  - [600, 280]
route:
  closed: false
  points: [[20, 200], [580, 200]]
start: [20, 200, 0]       # the left end, facing +x along the corridor
robot: {speed: 2.0, max_turn: 15.0, axle: 20.0}
perception: {azimuth_noise: 0.0, max_range: 60.0, fov: 360.0}
