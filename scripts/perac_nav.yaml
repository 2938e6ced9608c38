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
  poi:      {type: points_of_interest, n: 20, radius: 10, every: 2}      # 20 points per panorama
  views:    {type: log_polar_views, size: 16, radius: 12, every: 2}
  what:     {type: landmarks, capacity: 800, vigilance: 0.8, every: 2}   # one-shot landmark recruitment; ~2 new views per panorama at first
  where:    {type: azimuth_code, size: 36, sigma: 20.0, width: 720, every: 2}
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
    lookahead: 0.6           # m: pure pursuit 15 ticks ahead
    threshold: 0.3           # m: one robot width
    release: 0.1             # m
    bend_threshold: 0.15     # m
    bend_window: 0.6         # m
    demo_ticks: 300          # 30 s of demonstration ...
    observe_ticks: 300       # ... then 30 s of observing and correcting
    min_correction_ticks: 10
  motor:    {type: motor, device: robot, size: 36}
  error:    {type: sensorimotor_error}
  vigilance: {type: vigilance, tP_plus: 0.95, tP_minus: 0.8, tEa_plus: 30.0}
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
  phases:
    - {name: train, laps: 3, max_steps: 6000}
    - {name: test, laps: 2, max_steps: 3000, learning: false, evaluate: true,
       set: {teacher: {strategy: none}}}
  report:
    places: {output: places.count, reduce: last}
    landmarks: {output: what.count, reduce: last}
    teacher_active_fraction: {output: teacher.active, reduce: mean, phases: [train]}
