# The default arena2d world: the paper's simulated environment (Section IV, Fig. 4), in pixels.
type: arena2d
size: [400, 400]          # width, height; the origin is the bottom-left corner
# 12 landmarks on the walls, as in the paper's figure, spaced irregularly so that no two places see
# the same pattern of azimuths, and 2 inside (one in the notch of the route, one inside the loop),
# both >= 50 px from the route so that no azimuth swings wildly when the robot passes by.
# A landmark's identity is its index in this list.
landmarks:
  - [60, 0]               # 0..2: bottom wall
  - [190, 0]
  - [330, 0]
  - [400, 70]             # 3..5: right wall
  - [400, 210]
  - [400, 340]
  - [350, 400]            # 6..8: top wall
  - [220, 400]
  - [40, 400]
  - [0, 330]              # 9..11: left wall
  - [0, 180]
  - [0, 50]
  - [290, 200]            # 12: inside the notch
  - [140, 200]            # 13: inside the loop
# A square spanning 80..320 with a notch cut into its right side: three long straight parts
# (240 px each), two acute corners (45 deg: a 135 deg turn, at (320, 80) and (320, 320)) and a
# reflex corner (a 90 deg turn the other way, at (200, 200)) where the two legs of the notch are
# close to each other. Counter-clockwise; length ~1059 px, ~530 ticks a lap at speed 2.
route:
  closed: true
  points: [[80, 80], [320, 80], [200, 200], [320, 320], [80, 320]]
start: [200, 80, 0]       # mid bottom straight, heading along the route (+x)
robot: {speed: 2.0, max_turn: 15.0}   # turning radius 2 / (15 deg in rad) ~ 7.6 px
# Panoramic and compass-referenced. 1 deg of azimuth noise (a camera's precision, well under the
# 6 deg of the azimuth code): without any, the prescriptive and proscriptive runs are the same for
# every seed (only the human model draws random reaction delays), so 10 seeds would measure
# nothing; 2 deg already makes the place cells recruit 2-3 times as many places.
perception: {azimuth_noise: 1.0, max_range: null, fov: 360.0}
