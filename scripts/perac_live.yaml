# A live session (docs/live.md): you teach the bootstrapped PerAc network of scripts/perac_2d.yaml
# the route of the 2-D landmark arena yourself, from the page of `neurosim live scripts/perac_live.yaml`.
# Drive while it learns (the route is drawn in green); let go and it acts on its own; correct it
# when it drifts, as the paper's trainer did. Switch learning off on the page to test what it learned.
name: perac_live
description: Bootstrapped PerAc route learning in the 2-D arena, taught by a person from the live page
dt: 1.0
seed: 1

devices:
  world: {type: arena2d, file: ../robots/worlds/arena_loop.yaml}

groups:
  # -- perception: what x where -> places ------------------------------------------------
  # sigma 6 deg (not 20): the azimuth code must tell apart views ~10-20 px apart across the route,
  # or no place can exist beside the route and a correction only tilts the heading of the place on
  # it (with 20 deg a place spans ~50 px: 20-30 places a lap, neutral bands wider than the
  # trainer's 20 px tolerance). 6 deg over the 10 deg spacing of 36 neurons still codes an azimuth
  # smoothly; much sharper codes make 1-2 deg of perception noise recruit places of their own.
  percepts: {type: landmark_percepts, device: world, azimuths: 36, sigma: 6.0}
  merge:    {type: merge}
  places:   {type: place_cells, capacity: 400}     # 40-80 places used on the default world, ~200 at most elsewhere
  eps:      {type: transition}
  # -- place-action learning (Eq. 1-5) ---------------------------------------------------
  mean_mvt: {type: mean_movement}
  pa:       {type: lms_vigilance, size: 36, rate: 1.0}   # rate 1: Eq. 5 as printed
  # -- action ----------------------------------------------------------------------------
  # The trainer is you: strategy person takes its commands from the live page (arrow keys / WASD
  # or a gamepad's left stick; docs/live.md). person_turn 8: a held arrow key turns the robot 8 deg
  # a tick (a circle of ~14 px radius at 2 px a tick, tight enough for the route's corners); with the
  # arena's largest turn, 15 deg, a key held a moment too long at 20 ticks/s overshoots and the
  # route taught wobbles (and recruits places on each wobble). A gamepad's stick steers proportionally.
  teacher:  {type: teacher, device: world, strategy: person, size: 36, person_turn: 8.0}
  motor:    {type: motor, device: world, size: 36}
  error:    {type: sensorimotor_error}
  # tP+ 0.95 / tP- 0.8 / tEa+ 30 deg: confidence thresholds as in the paper's text (tEa+ 30 deg);
  # raising tP-/tP+ makes 1-2 deg of azimuth noise recruit places by the hundred.
  vigilance: {type: vigilance, tP_plus: 0.95, tP_minus: 0.8, tEa_plus: 30.0}
  wheels:   {type: heading_actuator, device: world}

links:
  - {from: percepts.what, to: merge, port: what}
  - {from: percepts.where, to: merge, port: where}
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

record: [places.count, places.max, teacher.active, vigilance, motor.heading]

run:
  device: world
  centres: places.winner
  # one open-ended phase: the session lasts until Ctrl-C (which saves the run directory)
  phases:
    - {name: teach, steps: 100000000}
  report:
    places: {output: places.count, reduce: last}
    # recruitments refused because every place cell was used (a warning at the first), and the tick
    # of the first (-1: none): the route needs more places than `places.capacity`
    places_refused: {output: places.refused, reduce: last}
    capacity_reached_tick: {output: places.refused_at, reduce: last}
    teacher_active_fraction: {output: teacher.active, reduce: mean}
