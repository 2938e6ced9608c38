# The project's main job: the paper's Fig. 1 vision front-end feeding the bootstrapped PerAc network
# of Fig. 2, on a simulated Koala in a 10 x 7 m room (Section V). Same PerAc groups as
# scripts/perac_2d.yaml; only the perception differs (a panoramic camera instead of landmark
# identities). Units: metres, seconds (dt), degrees.
name: perac_nav
description: Visual PerAc route learning (Fig. 1 + Fig. 2) on a PyBullet Koala in a 10 x 7 m room
dt: 0.1                      # seconds per tick: 0.4 m/s gives 4 cm per tick
seed: 1

devices:
  robot: {type: pybullet, file: ../robots/worlds/room_10x7.yaml}

groups:
  # -- Fig. 1: vision (every 2 ticks, the camera's period in the world file) -----------------------
  camera:   {type: panorama_camera, device: robot, every: 2}
  # 30 points per panorama (was 20): with 20 the constellation hangs on which few points win, and
  # P_M dropped from 1 to 0.86 within 8 cm; 30 points give smoother place fields (max deviation
  # 0.43 m instead of 0.67 m, all else equal, with the earlier vigilance thresholds). 40 adds little
  # and fills the landmark capacity; 45 (capacity 1200) gave 73 places with the present thresholds.
  poi:      {type: points_of_interest, n: 30, radius: 10, every: 2}
  views:    {type: log_polar_views, size: 16, radius: 12, every: 2}
  # one-shot landmark recruitment at vigilance 0.7 (was 0.8): broader landmarks, ~300 instead of
  # ~620 with 30 points; a view seen from a little farther stays the same landmark, so stored
  # constellations are not redrawn by every new landmark: 64 places instead of 109 (earlier
  # thresholds). 0.65 is too coarse (a parasitic detour near the cupboard).
  what:     {type: landmarks, capacity: 800, vigilance: 0.7, every: 2}
  # azimuth code 10 degrees wide (was 20, as in 2-D): at 3-5 m from the walls a 20-degree code
  # barely changes over a metre, P_M stayed compressed high (median 0.92) and places were confused
  # along the east side (max deviation 1.16 m); 10 degrees: median ~0.85, 5% quantile ~0.75
  where:    {type: azimuth_code, size: 36, sigma: 10.0, width: 720, every: 2}
  merge:    {type: merge, every: 2}
  # -- Fig. 2: places and place-action learning ----------------------------------------------------
  places:   {type: place_cells, capacity: 120}
  eps:      {type: transition}
  mean_mvt: {type: mean_movement}
  pa:       {type: lms_vigilance, size: 36, rate: 1.0}
  teacher:
    type: teacher
    device: robot
    strategy: human_model
    size: 36
    lookahead: 0.4           # m: pure pursuit 10 ticks ahead (was 0.6: the demonstrations cut the
                             # corners by ~0.2 m and the robot learned the cut; 0.4 m: max deviation
                             # 0.39 m instead of 0.43 m; the turning radius, 0.4 m/s / 60 deg/s = 0.38 m,
                             # allows no shorter)
    threshold: 0.3           # m: one robot width (the goal is 1.5 widths)
    release: 0.1             # m
    bend_threshold: 0.15     # m
    bend_window: 0.6         # m
    demo_ticks: 300          # 30 s of demonstration ...
    observe_ticks: 300       # ... then 30 s of observing and correcting
    demo_first: false        # tuned with cycles that start by observing (the figures in the README)
    min_correction_ticks: 10
  motor:    {type: motor, device: robot, size: 36}
  error:    {type: sensorimotor_error}
  # thresholds on the visual P_M distribution (not the 2-D one). Back at a place's centre on a later
  # lap P_M is only ~0.87 (median; after 8 cm of travel about 6 of the 30 points of interest are not
  # found again within 8 pixels, and one in six of those found changes landmark), so tP+ = 0.85 is "recognised with confidence" for about half of the revisits, and
  # tP- = 0.70 is P_M about 1 m from a place's centre (the lap-1 spacing). tEa+ = 40 degrees: a
  # 90-degree bend still gets two or three places. Seeds 1-5: 39-52 places (mean 45), max deviation
  # 0.35-0.55 m (mean 0.44 m). The earlier 0.9 / 0.75 / 30 gave 69-77 places and 0.39-1.31 m on
  # seeds 1-3: nearly every tick had P_M < tP+, so every teacher correction recruited a place,
  # often on top of one that already existed. Neighbours of this point (tP+ 0.84-0.86, tP- 0.68-0.72,
  # tEa+ 35-45) each gave a worse seed-1 run (0.49-0.90 m): the result is sensitive to them.
  vigilance: {type: vigilance, tP_plus: 0.85, tP_minus: 0.70, tEa_plus: 40.0}
  wheels:   {type: heading_actuator, device: robot}

links:
  - {from: camera.image, to: poi, port: image}
  - {from: camera.image, to: views, port: image}
  - {from: poi.points, to: views, port: points}
  - {from: views, to: what, port: views}
  - {from: poi.valid, to: what, port: valid}
  - {from: poi.columns, to: where, port: columns}
  - {from: camera.heading, to: where, port: heading}
  - {from: poi.valid, to: where, port: valid}
  - {from: what.activity, to: merge, port: what}
  - {from: where.where, to: merge, port: where}
  - {from: merge, to: places}
  - {from: vigilance, to: places, port: vigilance, kind: modulation}
  - {from: places.winner, to: eps}
  - {from: motor.performed, to: mean_mvt, delay: 1}
  - {from: eps, to: mean_mvt, port: epsilon, kind: modulation}
  - {from: places.winner, to: pa, port: input, kind: one_to_all, learn: true, init: zeros}
  - {from: mean_mvt, to: pa, port: desired}
  - {from: vigilance, to: pa, port: vigilance, kind: modulation, delay: 1}
  - {from: eps, to: pa, port: epsilon, kind: modulation}
  - {from: pa.prediction, to: motor}
  - {from: teacher.action, to: motor, port: desired}
  - {from: teacher.active, to: motor, port: control, kind: modulation}
  - {from: pa.prediction, to: error}
  - {from: motor.performed, to: error, port: desired}
  - {from: places.max, to: vigilance, port: PM}
  - {from: error.abs, to: vigilance, port: Ea}
  - {from: motor.heading, to: wheels}

record: [places.count, places.max, what.count, teacher.active, vigilance, motor.heading]

run:
  device: robot
  centres: places.winner
  snapshot: {image: camera.image, points: poi.points}   # panorama.png: the last panorama, its points of interest
  # neurosim basin / experiment teachers: every start renders its own panorama, so a coarse grid of
  # 12 starts; 1200 ticks are about two laps (600 ticks, half a lap, cannot tell a loop from a part)
  basin: {grid: 3, headings: 2, steps: 1200}
  phases:
    - {name: train, laps: 3, max_steps: 6000}
    - {name: test, laps: 2, max_steps: 3000, learning: false, evaluate: true,
       set: {teacher: {strategy: none}}}
  report:
    places: {output: places.count, reduce: last}
    landmarks: {output: what.count, reduce: last}
    teacher_active_fraction: {output: teacher.active, reduce: mean, phases: [train]}
