# An open route (a homing-like path from the first point to the last): an S through the arena.
# laps() then counts progress / length, 1.0 at the end of the path.
type: arena2d
size: [400, 400]
landmarks:
  - [50, 0]
  - [210, 0]
  - [360, 0]
  - [400, 150]
  - [400, 290]
  - [300, 400]
  - [120, 400]
  - [0, 260]
  - [0, 100]
  - [200, 260]            # inside, between the two upper legs of the S
route:
  closed: false
  points: [[60, 80], [320, 80], [320, 200], [80, 200], [80, 320], [340, 320]]   # 1000 px
start: [60, 80, 0]        # the first point, heading along the first segment
robot: {speed: 2.0, max_turn: 15.0}
perception: {azimuth_noise: 2.0, max_range: 300.0, fov: 360.0}   # a little noise and a finite range, as an example
