# A validation world (not used to tune): a rounded loop (an ellipse, no corner) seen from few,
# clustered landmarks, in pixels.
type: arena2d
size: [400, 400]
# 7 landmarks in two clusters at opposite corners, and one in the middle of the loop (115 px from
# the route): on the two other sides of the arena the view changes slowly.
landmarks:
  - [30, 0]
  - [110, 0]
  - [0, 70]
  - [400, 260]
  - [400, 350]
  - [330, 400]
  - [200, 200]            # inside
# An ellipse of radii 135 x 115 centred in the arena, as a 32-gon (11.25 deg turns every ~25 px);
# counter-clockwise from the bottom, ~785 px.
route:
  closed: true
  points: [[200, 85], [226, 87], [252, 94], [275, 104], [295, 119], [312, 136], [325, 156], [332, 178],
           [335, 200], [332, 222], [325, 244], [312, 264], [295, 281], [275, 296], [252, 306], [226, 313],
           [200, 315], [174, 313], [148, 306], [125, 296], [105, 281], [88, 264], [75, 244], [68, 222],
           [65, 200], [68, 178], [75, 156], [88, 136], [105, 119], [125, 104], [148, 94], [174, 87]]
start: [200, 85, 4.4]     # bottom of the ellipse, heading along the route
robot: {speed: 2.0, max_turn: 15.0}
perception: {azimuth_noise: 0.0, max_range: null, fov: 360.0}   # noiseless, as the schema's default
