# A reactive homing vehicle on arena2d: it turns towards a doorway marked by two beacons, drives to
# it and stops in front of it, with no map and no planning (a Braitenberg-style controller on
# egocentric bearings). Steering: two broad direction sensors at +-90 degrees on the sum of the two
# beacons' egocentric codes, turn rate = 6 (left - right). Speed: the "straight ahead" neuron of each
# code; as the vehicle nears the doorway the two beacons move apart in its view (each at
# atan(20 / d) from the axis), the straight-ahead activity falls, and a relu sets the speed to 0
# about 30 px from the goal. Shows: landmark_percepts egocentric, select, turn_actuator with its
# speed port, init: {matrix: ...}.
#
#   neurosim run scripts/examples/homing.yaml
#   tests/test_examples.py::test_homing_reaches_the_doorway_and_stops
name: homing
description: a vehicle steers to the doorway between two beacons and stops in front of it
dt: 1.0
seed: 0

devices:
  world: {type: arena2d, file: ../../robots/worlds/arena_beacons.yaml}

groups:
  # 16 neurons, 22.5 degrees apart; sigma 30 degrees: broad, overlapping receptive fields
  eyes: {type: landmark_percepts, device: world, azimuths: 16, sigma: 30.0, egocentric: true}
  left_beacon: {type: select, index: 0}               # (16,): row 0 of eyes.where
  right_beacon: {type: select, index: 1}              # (16,): row 1
  both: {type: neurons, size: 16}                     # the two codes summed (two links, one port)
  # neuron 4 prefers 90 degrees to the left, neuron 12 90 degrees to the right: the goal anywhere in
  # front or to a side gives a difference that says which way to turn
  sides: {type: select, index: [4, 12]}               # (2,): [left, right]
  ahead: {type: select, index: 0}                     # (1,): straight ahead
  # turn rate (deg/tick) = 6 (left - right): 6 degrees/tick with the goal 90 degrees to one side,
  # about 0.1 degree/tick per degree of bearing near the axis
  turn: {type: neurons, size: 1}
  # speed = relu(2.15 ahead - 2.28): 2 px/tick far away (ahead = 2: both beacons straight ahead),
  # 0 when each beacon is 34 degrees off the axis (ahead = 2 exp(-34^2 / (2 30^2)) = 1.06), that is
  # atan(20 / d) = 34 degrees, d = 30 px from the doorway; 0 too while the goal is behind (the
  # vehicle turns on the spot)
  speed: {type: neurons, size: 1, transfer: relu, threshold: 2.28}
  motor: {type: turn_actuator, device: world}

links:
  - {from: eyes.where, to: left_beacon}
  - {from: eyes.where, to: right_beacon}
  - {from: left_beacon, to: both}
  - {from: right_beacon, to: both}
  - {from: both, to: sides}
  - {from: both, to: ahead}
  - {from: sides, to: turn, kind: one_to_all, init: {matrix: [[6.0, -6.0]]}}
  - {from: ahead, to: speed, weight: 2.15}
  - {from: turn, to: motor}
  - {from: speed, to: motor, port: speed}

record: [turn, speed]

run: {steps: 400}
