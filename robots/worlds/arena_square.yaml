# A simple square loop (a sanity check: four 90 deg corners, no acute bends).
type: arena2d
size: [400, 400]
landmarks:                # 8 landmarks on the walls, two per wall, not symmetric
  - [80, 0]
  - [280, 0]
  - [400, 110]
  - [400, 300]
  - [320, 400]
  - [130, 400]
  - [0, 350]
  - [0, 160]
route:
  closed: true
  points: [[100, 100], [300, 100], [300, 300], [100, 300]]   # 800 px, counter-clockwise
start: [200, 100, 0]      # mid bottom side, heading +x along the route
robot: {speed: 2.0, max_turn: 15.0}
perception: {azimuth_noise: 0.0, max_range: null, fov: 360.0}
