# Two beacons 40 px apart (a doorway, the goal between them) in an empty arena, for the homing
# vehicle of scripts/examples/homing.yaml. The route is not used by the vehicle; a world file needs one.
type: arena2d
size: [400, 400]
landmarks:
  - [280, 320]            # left beacon (seen from the south)
  - [320, 320]            # right beacon; the goal is (300, 320)
route:
  closed: true
  points: [[100, 100], [300, 100], [300, 300], [100, 300]]
start: [60, 60, 0]        # lower left, facing +x: the goal is 47 degrees to the left, 354 px away
robot: {speed: 2.0, max_turn: 15.0, axle: 20.0}
perception: {azimuth_noise: 0.0, max_range: null, fov: 360.0}
