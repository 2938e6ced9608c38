# Bootstrapped PerAc route learning (paper Fig. 2) in the 2-D landmark arena (Section IV).
# The tick-by-tick data flow is described in docs/perac-dataflow.md.
name: perac_2d
description: Bootstrapped PerAc route learning (Fig. 2) in the 2-D landmark arena
dt: 1.0
seed: 1

devices:
  world: {type: arena2d, file: ../robots/worlds/arena_loop.yaml}

groups:
  # -- perception: what x where -> places ------------------------------------------------
  percepts: {type: landmark_percepts, device: world, azimuths: 36, sigma: 20.0}
  merge:    {type: merge}
  places:   {type: place_cells, capacity: 400}
  eps:      {type: transition}
  # -- place-action learning (Eq. 1-5) ---------------------------------------------------
  mean_mvt: {type: mean_movement}
  pa:       {type: lms_vigilance, size: 36, rate: 1.0}
  # -- action ----------------------------------------------------------------------------
  teacher:  {type: teacher, device: world, strategy: human_model, size: 36, threshold: 20.0}
  motor:    {type: motor, device: world, size: 36}
  error:    {type: sensorimotor_error}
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
  phases:
    - {name: train, laps: 4, max_steps: 20000}
    - {name: test, laps: 2, max_steps: 4000, learning: false, evaluate: true,
       set: {teacher: {strategy: none}}}
  report:
    places: {output: places.count, reduce: last}
    teacher_active_fraction: {output: teacher.active, reduce: mean, phases: [train]}
