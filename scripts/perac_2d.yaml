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
  # The trainers (neurosim/groups/teachers.py). Shared by the three strategies:
  #  * threshold 20: the paper's proscriptive threshold (20 px); release 5 (= threshold / 4): the
  #    proscriptive trainer lets go once the robot is back on the route, not half-way;
  #  * lookahead 14: when the trainer drives along the route (prescriptive, the human's
  #    demonstrations) he steers at the route 14 px ahead, ~2 turning radii (7.6 px): a smooth
  #    guide that takes the corners the way a driver does. With 10 px the guide hugs the route
  #    so tightly that a purely prescriptive network often replays it well (see docs/results.md);
  #  * correction_lookahead 10: when he takes over to bring the robot back (proscriptive, the
  #    human's corrections) he steers decisively, at the route 10 px ahead, so that the movement
  #    he imposes differs from the robot's by more than tEa+ (30 deg) even 10 px away from the
  #    route and a place of its own is recruited there (the border of the basin).
  # The human model's own parameters (a model, not a measurement): the same 20 px tolerance on
  # straight parts as the proscriptive trainer (human_threshold unset); 10 px within 40 px of a
  # bend (the route turns > 30 deg), where errors matter more; he reacts after 5-8 ticks
  # (10-16 px of travel); a correction lasts >= 10 ticks and, once the robot is back within 5 px,
  # goes on as a precise demonstration along the route for 20 more ticks (40 px) before he lets
  # go (without it the robot learns to leave the route again the way it came back); after each
  # 550 ticks (~1 lap) of observing he demonstrates for 50 ticks (demo_first false: he starts by
  # observing, as the first demonstration is left out). No first demonstration lap
  # (first_demo_laps 0): a network first shaped by a demonstration lap learns headings parallel
  # to the route that the later corrections do not undo (a neutral band, like prescriptive).
  # Near bends he anticipates (bend_anticipation 15): he judges the distance the robot would be
  # at 15 ticks on, going on as it moves: his reaction delay (5-8 ticks) plus the 9 ticks the
  # robot needs for a 135 deg turn at 15 deg a tick, so that a robot running straight into a sharp
  # corner is taken over before it passes the corner. Without it (0) he reacts only once the robot
  # has overshot by 10 px: the places past the corner learn headings back to the route while the
  # place at the corner keeps the straight's heading, a fold or an eddy in the learned field (seeds
  # 1-12: seed 11 slides along such a fold out of the arena, seed 1 circles at (320, 80) for ~600
  # ticks; with 15: neither, autonomous max deviation 13 px instead of 28, docs/results.md).
  teacher:  {type: teacher, device: world, strategy: human_model, size: 36,
             threshold: 20.0, release: 5.0, lookahead: 14.0, correction_lookahead: 10.0,
             bend_threshold: 10.0, bend_angle: 30.0, bend_window: 40.0, bend_anticipation: 15,
             reaction_ticks: 5, reaction_jitter: 3, min_correction_ticks: 10, settle_ticks: 20,
             first_demo_laps: 0.0, demo_ticks: 50, observe_ticks: 550, demo_first: false}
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
  # e_t and e_p are measured on the attractor, as in the paper (Fig. 4: "the mean position of the
  # robot after a long time"): 4 training laps (the paper's), then 2 autonomous laps not measured
  # (the robot settles on what it learned), then 2 measured autonomous laps. A robot that
  # diverges or sticks to a parasitic attractor ends a phase at max_steps.
  # neurosim basin / experiment teachers: 10 x 10 positions x 4 headings, 2,000 ticks, classified on
  # the last 1,000. A start still on its way then (its window's halves farther apart than the merge
  # tolerance, `unsettled` in basin.json) is run on by 1,000 ticks, at most twice, and classified on
  # its latest window: a robot that left the arena at a corner takes 1,300 ticks to come back
  # round and follow the route (seeds 1 and 26 of the human model, docs/results.md), and counting
  # its return as an attractor of its own was a measurement error. extend 0 gives the basins the
  # README's 10-seed table was measured with (`--basin-extend 0`).
  basin: {grid: 10, headings: 4, steps: 2000, extend: 2}
  phases:
    - {name: train, laps: 4, max_steps: 20000}
    - {name: settle, laps: 2, max_steps: 4000, learning: false, set: {teacher: {strategy: none}}}
    - {name: test, laps: 2, max_steps: 4000, learning: false, evaluate: true,
       set: {teacher: {strategy: none}}}
  report:
    places: {output: places.count, reduce: last}
    # recruitments refused because every place cell was used (a warning at the first), and the tick
    # of the first (-1: none): the route needs more places than `places.capacity`
    places_refused: {output: places.refused, reduce: last}
    capacity_reached_tick: {output: places.refused_at, reduce: last}
    teacher_active_fraction: {output: teacher.active, reduce: mean, phases: [train]}
