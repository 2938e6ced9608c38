# A Braitenberg vehicle 2b ("aggression"): two light sensors, each wired to the wheel on the other
# side (crossed, excitatory), so the wheel opposite the light turns faster and the vehicle turns
# towards the light and drives at it. Swap the wires (init matrix [[2, 0], [0, 2]]: vehicle 2a,
# "fear") and it turns away. Written with the generic pieces of docs/groups.md.
#
#   python -m neurosim.cli run scripts/braitenberg.yaml
name: braitenberg
description: Braitenberg vehicle 2b on arena2d, two direction sensors crossed to two wheels
dt: 1.0
seed: 0

devices:
  world: {type: arena2d, file: ../robots/worlds/arena_light.yaml}

templates:
  # sigma 60 degrees: each sensor sees a wide cone (as a photocell would), so the two overlap
  # straight ahead and their difference grows smoothly with the light's bearing
  eye: &eye {type: landmark_percepts, device: world, azimuths: 8, sigma: 60.0, egocentric: true}

groups:
  eyes: *eye                                        # (1, 8): the light's bearing, 45 degrees a neuron
  light: {type: select, index: 0}                   # (8,): the row of landmark 0 (the light)
  # neuron 1 prefers 45 degrees to the left, neuron 7 315 = 45 degrees to the right
  sensors: {type: select, index: [1, 7]}            # (2,): [left sensor, right sensor]
  # bias 1: both wheels turn at 1 px/tick with no light; gain 2 (below) keeps the speed under
  # 5 px/tick and turns the vehicle by about 0.1 degree per tick and degree of bearing
  drive: {type: neurons, size: 2, bias: 1.0}        # [left wheel, right wheel]
  wheels: {type: wheel_actuator, device: world}

links:
  - {from: eyes.where, to: light}
  - {from: light, to: sensors}
  # crossed: the left wheel is driven by the right sensor and the right wheel by the left one
  - {from: sensors, to: drive, kind: one_to_all, init: {matrix: [[0.0, 2.0], [2.0, 0.0]]}}
  - {from: drive, to: wheels}

record: [sensors, drive]

run: {device: world, steps: 300}
