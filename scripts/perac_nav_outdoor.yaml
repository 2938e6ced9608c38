# The paper's outdoor experiment (Section V, Fig. 5 right): the same Fig. 1 + Fig. 2 network as
# scripts/perac_nav.yaml on the Koala, on a ~200 m loop among distant buildings and trees
# (robots/worlds/outdoor_loop.yaml). "After two laps of proscriptive learning (14 place-action
# associations learned), the 200 m are covered in 9 mn." Only the scale changes: the tick, and the
# trainer's distances (metres), which are ~5-10 times the indoor ones. Units: metres, seconds, degrees.
name: perac_nav_outdoor
description: Visual PerAc route learning outdoors (Fig. 5, right) on a PyBullet Koala, a 200 m loop
dt: 0.25                     # seconds per tick: 0.4 m/s gives 10 cm per tick, a 201 m lap is ~2000 ticks
                             # (indoors 0.1 s; the heading controller's gain 3/s x 0.25 s stays below 1)
seed: 1

devices:
  # render_workers 1: a second process renders half of each panorama's 6 views while this one
  # renders the other half. The same pixels, so the same run (on the indoor main job: 52.9 -> 43.1 s
  # wall on 2 idle cores, ~20 % more CPU). Set it to 0 when no core is free:
  # `--set devices.robot.render_workers=0`.
  robot: {type: pybullet, file: ../robots/worlds/outdoor_loop.yaml, render_workers: 1}

groups:
  # -- Fig. 1: vision, as indoors (every 2 ticks = 0.5 s = 20 cm, the world file's camera period) --
  camera:   {type: panorama_camera, device: robot}   # every: the world's camera.every (its frame period)
  poi:      {type: points_of_interest, n: 30, radius: 10, every: camera}
  views:    {type: log_polar_views, size: 16, radius: 12, every: camera}
  what:     {type: landmarks, capacity: 1200, vigilance: 0.8, every: camera}
  where:    {type: azimuth_code, device: robot, size: 36, sigma: 10.0, every: camera}  # W: the panorama's
  merge:    {type: merge, every: camera}
  # the constellation's trace, as indoors (scripts/perac_nav.yaml says why): here the last ~3
  # panoramas are ~60 cm of travel. Without it: max deviation 4.0 m, 121 places
  trace:    {type: leaky_integrator, decay: 0.5, every: camera}
  # -- Fig. 2: places and place-action learning ----------------------------------------------------
  places:   {type: place_cells, capacity: 200}
  eps:      {type: transition}
  mean_mvt: {type: mean_movement}
  # rate 0.5 (Eq. 5's learning rate; 1 is the equation as printed): at each transition a place's
  # action moves half-way to the mean movement of the visit, so one uncorrected visit (the robot's
  # own drift on the observed stretches) no longer replaces what a correction taught it. Chosen on
  # seeds 1-5 (max deviation 4.22 / 2.41 / 1.32 / 1.43 / 1.67 m against 1.63 / 3.98 / 2.28 / 2.33 /
  # 5.26 at rate 1), then checked on seeds 6-15: 3 of 10 under 2 m against none, mean 2.81 m
  # against 3.73 (docs/results.md). Neither meets the goal of every seed under 2 m.
  pa:       {type: lms_vigilance, size: 36, rate: 0.5}
  teacher:
    type: teacher
    device: robot
    # the paper trained outdoors with "two laps of proscriptive learning"; here proscriptive alone
    # (threshold 1 m) left the autonomous lap 6.7 m inside the loop (max deviation), the human model
    # (demonstrations, then observing-correcting) 4.0 m: no basin is built without the demonstrations
    strategy: human_model
    size: 36
    lookahead: 3.0           # m: pure pursuit 30 ticks ahead; the loop's corners are 3 m chamfers
    threshold: 1.0           # m: he takes over beyond 1 m (the goal is within 2 m) ...
    release: 0.3             # m: ... and lets go once back within 30 cm
    # human_model: the indoor distances at outdoor scale
    bend_threshold: 0.6      # m: a tighter watch near the corners
    bend_window: 4.0         # m
    demo_ticks: 400          # 100 s (40 m) of demonstration ...
    observe_ticks: 800       # ... then 200 s (80 m) of observing and correcting
    demo_first: false        # tuned with cycles that start by observing
    min_correction_ticks: 20 # 5 s
  motor:    {type: motor, device: robot, size: 36}
  error:    {type: sensorimotor_error}
  # thresholds on the outdoor P_M of the traced constellation: during training its median is 0.72
  # (quartiles 0.66 / 0.79), far below the indoor one (distant buildings fill few columns, so few
  # points, and which points win changes from panorama to panorama). tP- = 0.55 and tP+ = 0.75 sit
  # below its first quartile and near its third; tEa+ = 25 degrees (indoors 40) so that the
  # 45-degree chamfers of the corners get their own places: with 30 the autonomous lap cut the
  # north-west corner by 2.2 m. Measured (seed 1): 0.75 / 0.55 / 25 -> 1.63 m, 61 places;
  # 0.75 / 0.60 / 25 -> 2.32 m, 74; 0.75 / 0.55 / 30 -> 2.17 m, 58; 0.75 / 0.60 / 30 -> 2.19 m, 68;
  # 0.80 / 0.65 / 30 -> 2.39 m, 93; 0.70 / 0.55 / 30 -> 3.74 m, 51.
  vigilance: {type: vigilance, tP_plus: 0.75, tP_minus: 0.55, tEa_plus: 25.0}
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
  snapshot: {image: camera.image, points: poi.points}
  basin: {grid: 2, headings: 2, steps: 2400}   # 8 starts (each renders its panoramas), 1.2 laps each
  phases:
    - {name: train, laps: 2, max_steps: 6000}     # the paper's two laps of proscriptive learning
    - {name: test, laps: 1, max_steps: 4000, learning: false, evaluate: true,
       set: {teacher: {strategy: none}}}
  report:
    places: {output: places.count, reduce: last}
    # recruitments refused because every place cell was used (a warning at the first), and the tick
    # of the first (-1: none): the route needs more places than `places.capacity`
    places_refused: {output: places.refused, reduce: last}
    capacity_reached_tick: {output: places.refused_at, reduce: last}
    landmarks: {output: what.count, reduce: last}
    teacher_active_fraction: {output: teacher.active, reduce: mean, phases: [train]}
