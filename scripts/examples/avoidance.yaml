# An obstacle-avoiding Braitenberg vehicle (2a, "fear": uncrossed excitatory wires) on arena2d,
# driven by a wheel actuator, along a corridor whose walls are posts: every post is seen only
# within 60 px (the world's max_range). A post ahead and to the left excites the left sensor, which
# speeds up the left wheel: the vehicle veers right, away from it (and symmetrically). With nothing
# in range both wheels turn at 2 px/tick: straight on. It crosses the corridor between the five
# obstacles, the walls pushing it back whenever it veers too far.
# Sensors: the posts' egocentric codes where (55, 12) -> `select` columns 1 and 11 (30 degrees left
# and right, axis 1) -> a `modulation` sum over the posts for each side -> `concat` [left, right].
# Shows: wheel_actuator, select along axis 1, modulation reduce sum, concat, templates.
#
#   neurosim run scripts/examples/avoidance.yaml
#   tests/test_examples.py::test_avoidance_crosses_the_corridor
name: avoidance
description: a vehicle crosses a corridor of posts without touching them (Braitenberg 2a, wheels)
dt: 1.0
seed: 0

devices:
  world: {type: arena2d, file: ../../robots/worlds/arena_posts.yaml}

templates:
  side: &side {type: neurons, size: 1}       # one sensor: the activity of one column, all posts summed

groups:
  # 12 neurons, 30 degrees apart, sigma 25: a post 30 degrees to the left excites column 1 fully,
  # one straight ahead excites both columns equally (exp(-30^2 / (2 25^2)) = 0.49)
  eyes: {type: landmark_percepts, device: world, azimuths: 12, sigma: 25.0, egocentric: true}
  left_column: {type: select, index: 1, axis: 1}     # (55,): each post, 30 degrees to the left
  right_column: {type: select, index: 11, axis: 1}   # (55,): 30 degrees to the right
  left: *side
  right: *side
  sensors: {type: concat}                            # (2,): [left, right]
  # uncrossed: left sensor -> left wheel, gain 3 (below): one post 30 degrees to a side makes a
  # wheel difference of 3 px/tick, a turn of 3 / 20 rad = 8.6 degrees per tick (gains 0.5 - 2 pass
  # the posts closer, 13 - 19 px; 3 keeps 33 px away and stays 36 px from the walls)
  drive: {type: neurons, size: 2, bias: 2.0}         # [left wheel, right wheel]
  wheels: {type: wheel_actuator, device: world}

links:
  - {from: eyes.where, to: left_column}
  - {from: eyes.where, to: right_column}
  - {from: left_column, to: left, kind: modulation, reduce: sum}
  - {from: right_column, to: right, kind: modulation, reduce: sum}
  - {from: left, to: sensors, port: a}
  - {from: right, to: sensors, port: b}
  - {from: sensors, to: drive, weight: 3.0}
  - {from: drive, to: wheels}

record: [sensors, drive]

run: {steps: 300}                  # it reaches the far end (x 580) at tick 272
