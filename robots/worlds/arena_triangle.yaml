# A validation world (not used to tune): a triangle-ish loop with one very sharp bend, in pixels.
type: arena2d
size: [400, 400]
# 9 landmarks, fewer than the default world's, irregular on the walls, and one inside the triangle
# (>= 50 px from the route).
landmarks:
  - [40, 0]
  - [250, 0]
  - [400, 40]
  - [400, 300]
  - [300, 400]
  - [120, 400]
  - [0, 360]
  - [0, 150]
  - [150, 200]            # inside
# A tip at (350, 200) where the route turns by 133 deg (interior angle 47 deg: within 35 px of the
# tip the two legs are closer than 30 px), and two 113 deg corners on the left. Counter-clockwise,
# ~914 px.
route:
  closed: true
  points: [[50, 70], [350, 200], [50, 330]]
start: [200, 135, 23.4]   # on the lower leg, heading along it
robot: {speed: 2.0, max_turn: 15.0}
perception: {azimuth_noise: 1.0, max_range: null, fov: 360.0}
