# A validation world (not used to tune): a kidney-shaped loop, rounded, with a dent (a bend the
# other way) on top; landmarks inside the arena rather than on its walls, in pixels.
type: arena2d
size: [400, 400]
# 8 landmarks scattered inside the arena, outside the loop but for one, all >= 50 px from the route.
landmarks:
  - [30, 40]
  - [200, 25]
  - [370, 60]
  - [375, 330]
  - [270, 370]
  - [110, 350]
  - [20, 260]
  - [200, 160]            # inside the loop, under the dent
# An ellipse of radii 140 x 110 with its top pushed 90 px down (the dent), as a 36-gon;
# counter-clockwise from the right end, ~805 px.
route:
  closed: true
  points: [[340, 200], [338, 219], [332, 238], [321, 255], [307, 269], [290, 276], [270, 272], [248, 254],
           [224, 231], [200, 220], [176, 231], [152, 254], [130, 272], [110, 276], [93, 269], [79, 255],
           [68, 238], [62, 219], [60, 200], [62, 181], [68, 162], [79, 145], [93, 129], [110, 116],
           [130, 105], [152, 97], [176, 92], [200, 90], [224, 92], [248, 97], [270, 105], [290, 116],
           [307, 129], [321, 145], [332, 162], [338, 181]]
start: [200, 90, 0]       # bottom of the loop, heading +x along the route
robot: {speed: 2.0, max_turn: 15.0}
perception: {azimuth_noise: 2.0, max_range: null, fov: 360.0}   # a noisier compass
