# One light (a point landmark) in the middle of an empty arena, for reactive vehicles
# (scripts/braitenberg.yaml). The route is not used by the vehicle; a world file needs one.
type: arena2d
size: [400, 400]
landmarks:
  - [200, 200]            # the light
route:
  closed: true
  points: [[100, 100], [300, 100], [300, 300], [100, 300]]
start: [40, 60, 0]        # lower left, facing +x: the light is 41 degrees to the left
robot: {speed: 2.0, max_turn: 15.0, axle: 20.0}
perception: {azimuth_noise: 0.0, max_range: null, fov: 360.0}
