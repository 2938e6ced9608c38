# The project's main job: the paper's Fig. 1 vision front-end feeding the bootstrapped PerAc network
# of Fig. 2, on a simulated Koala in a 10 x 7 m room (Section V). Same PerAc groups as
# scripts/perac_2d.yaml; only the perception differs (a panoramic camera instead of landmark
# identities). Units: metres, seconds (dt), degrees.
name: perac_nav
description: Visual PerAc route learning (Fig. 1 + Fig. 2) on a PyBullet Koala in a 10 x 7 m room
dt: 0.1                      # seconds per tick: 0.4 m/s gives 4 cm per tick
seed: 1

devices:
  # render_workers 1: a second process renders half of each panorama's 6 views while this one
  # renders the other half. The same pixels, so the same run: the full main job took 52.9 -> 43.1 s
  # wall on 2 idle cores (December 18, `record.npz` identical), ~20 % more CPU (the images cross a
  # pipe). Set it to 0 when no core is free: `--set devices.robot.render_workers=0`.
  robot: {type: pybullet, file: ../robots/worlds/room_10x7.yaml, render_workers: 1}

groups:
  # -- Fig. 1: vision, at the camera's frame period (camera.every of the world file: 2 ticks) --------
  camera:   {type: panorama_camera, device: robot}   # every: the world's camera.every (its frame period)
  # 30 points per panorama (was 20): with 20 the constellation hangs on which few points win, and
  # P_M dropped from 1 to 0.86 within 8 cm; 30 points give smoother place fields (max deviation
  # 0.43 m instead of 0.67 m, all else equal, with the earlier vigilance thresholds). 40 adds little
  # and fills the landmark capacity; 45 (capacity 1200) gave 73 places with the present thresholds.
  # ~40 % of the points sit on the far walls' top edges against the empty sky: they are the stable
  # part of the constellation (far, slow in azimuth). margin_top: 24 (or a ceiling, room.ceiling)
  # moves them onto nearer textures: revisit similarity 0.93 -> 0.75, 1 m away 0.79 -> 0.40; with
  # tP+ / tP- re-set to 0.76 / 0.40 fewer places (room_8x8 36 instead of 111) but e_t 0.10-0.19 m
  # instead of ~0.08 (docs/results.md); not adopted
  poi:      {type: points_of_interest, n: 30, radius: 10, every: camera}
  views:    {type: log_polar_views, size: 16, radius: 12, every: camera}
  # one-shot landmark recruitment at vigilance 0.7 (was 0.8): broader landmarks, ~300 instead of
  # ~620 with 30 points; a view seen from a little farther stays the same landmark, so stored
  # constellations are not redrawn by every new landmark: 64 places instead of 109 (earlier
  # thresholds). 0.65 is too coarse (a parasitic detour near the cupboard).
  what:     {type: landmarks, capacity: 800, vigilance: 0.7, every: camera}
  # azimuth code 10 degrees wide (was 20, as in 2-D): at 3-5 m from the walls a 20-degree code
  # barely changes over a metre, P_M stayed compressed high (median 0.92) and places were confused
  # along the east side (max deviation 1.16 m); 10 degrees: median ~0.85, 5% quantile ~0.75
  where:    {type: azimuth_code, device: robot, size: 36, sigma: 10.0, every: camera}  # W: the panorama's
  merge:    {type: merge, every: camera}
  # a short trace of the constellation (not in the paper's equations): out = 0.5 out + 0.5 m at
  # each panorama, so the place cells see the last ~3 panoramas (~20 cm of travel). A single
  # panorama loses ~6 of its 30 points from one frame to the next, and near an object that sweeps
  # across the background far more: frame-to-frame similarity 0.88 median (0.47 at the 5% quantile
  # in room_8x8); with the trace 0.98 (0.86), and back at a place's centre on a later lap 0.95
  # instead of 0.88, while the similarity 1 m away rises less (0.71 -> 0.78): recognition stands out
  # of the noise. With the trace and the thresholds below (and before the trainer's first
  # demonstration lap) the default room was followed within 0.30 m instead of 0.46 m, the rooms of
  # robots/worlds/ not used for tuning within 0.43-0.66 m instead of 0.64-1.07 m (seed 1, docs/results.md).
  # decay 0.7 (a longer trace) was not better.
  trace:    {type: leaky_integrator, decay: 0.5, every: camera}
  # -- Fig. 2: places and place-action learning ----------------------------------------------------
  places:   {type: place_cells, capacity: 120}
  eps:      {type: transition}
  mean_mvt: {type: mean_movement}
  # min_visit 3 (not in the paper): a visit shorter than 3 ticks, i.e. a single camera frame (every
  # 2 ticks), does not adapt its place (Eq. 4-5's delayed term). A place that wins for one frame at
  # the border of its field on a later lap no longer replaces its movement by that border's
  # (room_9x9_hex, docs/results.md: a corner place took the side's heading from a 2-tick win 1 m
  # early, and the robot drove into the wall). 3 was the one value tried (one frame plus a tick);
  # over 5 rooms x 5 seeds and 5 held-out rooms x 5 seeds, 3 runs of 50 beyond the goal instead of
  # 10, the default room within 1.5 widths on seeds 1-15. Outdoors it was not better (not set there).
  pa:       {type: lms_vigilance, size: 36, rate: 1.0, min_visit: 3}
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
    # near bends he judges where the robot will be 20 ticks (2 s) on, going on as it moves: his
    # reaction delay (5-8 ticks) plus the ~15 ticks a 90-degree turn takes at 60 deg/s (the rule
    # of scripts/perac_2d.yaml). A robot that would run wide is taken over before the corner, and
    # the corner's places learn his turn rather than the robot's own wide one. Seeds 1-5 of the
    # default room and of the 4 other rooms of robots/worlds/ (docs/results.md): over the goal
    # (1.5 widths here, 2 elsewhere) on 1 run of 25 instead of 3, mean max deviation 1.20 instead
    # of 1.44 widths; 10 ticks: 2 of 25, 1.31
    bend_anticipation: 20
    # he first shows the whole route once (one lap of demonstration), then alternates observing-
    # correcting and demonstrating. Without the first lap the robot's first, uninformed laps are
    # only corrected, and it learned the trainer's late corrections (the staircase on the diagonal
    # of room_9x7_tri): over the default room and the four unseen rooms, seeds 1-3, 11 of 12
    # unseen-room runs within 2 widths with it, 8 of 12 without (docs/results.md)
    first_demo_laps: 1
    demo_ticks: 300          # 30 s of demonstration ...
    observe_ticks: 300       # ... then 30 s of observing and correcting
    demo_first: false        # each cycle starts by observing
    min_correction_ticks: 10
  motor:    {type: motor, device: robot, size: 36}
  error:    {type: sensorimotor_error}
  # thresholds on the visual P_M distribution (of the traced constellation, not the 2-D one). Back
  # at a place's centre on a later lap P_M is ~0.95 (median), 0.87 half a metre away, 0.78 at 1 m:
  # tP+ = 0.94 is "recognised with confidence", tP- = 0.80 a place every ~1 m on the first lap.
  # tEa+ = 40 degrees: a 90-degree bend still gets two or three places. Measured on the five
  # rooms (default + four unseen, seed 1, before the first demonstration lap), worst max
  # deviation: 0.94 / 0.80 / 40 -> 0.66 m; 0.93 / 0.78 -> 0.70 m; 0.94 / 0.78 -> 0.78 m;
  # 0.95 / 0.80 -> 0.70 m; tEa+ 35 -> 1.18 m and 45 -> 0.74 m. Without the trace the best were 0.85 / 0.70 / 40 (default room 0.46 m, unseen
  # rooms up to 1.07 m): every panorama's noise counted as "not recognised".
  vigilance: {type: vigilance, tP_plus: 0.94, tP_minus: 0.80, tEa_plus: 40.0}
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
  - {from: merge, to: trace}
  - {from: trace, to: places}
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
    # recruitments refused because every place cell was used (a warning at the first), and the tick
    # of the first (-1: none): the route needs more places than `places.capacity`
    places_refused: {output: places.refused, reduce: last}
    capacity_reached_tick: {output: places.refused_at, reduce: last}
    landmarks: {output: what.count, reduce: last}
    teacher_active_fraction: {output: teacher.active, reduce: mean, phases: [train]}
