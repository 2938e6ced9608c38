# Sensor fusion in a neural field: three noisy compasses read the same heading (60 degrees, each
# with Gaussian noise of 30 degrees std, its own seeded `noise` group); each reading is coded on
# 36 neurons; `concat` puts the three codes end to end (108,); a fixed `one_to_all` link read from
# an .npy file (`init: {file: ...}`, the sum of the three codes: [I I I], made by
# `np.save('fusion_weights.npy', np.hstack([np.eye(36)] * 3))`) feeds a neural field whose
# lateral excitation and slow time constant integrate the votes over time into one stable bump;
# `select` takes the field's sector 30-80 degrees (neurons 3-8) for a "facing north-east" detector.
# Repeated blocks (the three noises, the three codes) are `templates:`. Shows: noise, concat, select
# with range, init from .npy, templates.
#
#   neurosim run scripts/examples/fusion.yaml
#   tests/test_examples.py::test_fusion_field_beats_one_sensor
name: fusion
description: three noisy compasses fused by a neural field (noise, concat, select, init file, templates)
seed: 0

templates:
  noise: &noise {type: noise, dist: gaussian, std: 30.0}           # degrees
  # each compass: the heading plus its noise (two links into one port are summed), coded
  code: &code {type: population_code, size: 36, sigma: 20.0, circular: true}

groups:
  heading: {type: constant, value: 60.0}
  noise1: *noise
  noise2: *noise
  noise3: *noise
  code1: *code
  code2: *code
  code3: *code
  votes: {type: concat}                                            # (108,): [code1, code2, code3]
  field:
    type: neural_field
    size: 36
    tau: 20.0        # slow: each tick's votes move u by 1/20 of the way: an average over ~20 ticks
    h: -1.0          # a unanimous vote (peak 3) lifts u well above 0; one outlier (peak 1) does not
    w_exc: 1.0       # local excitation: once formed, the bump holds against single outlier votes
    sigma_exc: 2.0
    w_global: 1.0    # global inhibition: one narrow bump (2-3 neurons above 0.5)
  estimate: {type: decode, size: 36, circular: true}
  one_compass: {type: decode, size: 36, circular: true}            # compass 1 alone, to compare
  sector: {type: select, range: [3, 9]}                            # neurons 3..8: 30-80 degrees
  facing_ne: {type: neurons, size: 1, transfer: threshold, threshold: 0.5}

links:
  - {from: heading, to: code1}
  - {from: noise1, to: code1}
  - {from: heading, to: code2}
  - {from: noise2, to: code2}
  - {from: heading, to: code3}
  - {from: noise3, to: code3}
  - {from: code1, to: votes, port: a}
  - {from: code2, to: votes, port: b}
  - {from: code3, to: votes, port: c}
  # the three codes summed, neuron by neuron
  - {from: votes, to: field, kind: one_to_all, init: {file: fusion_weights.npy}}
  - {from: field, to: estimate}
  - {from: code1, to: one_compass}
  - {from: field, to: sector}
  - {from: sector, to: facing_ne, kind: modulation, reduce: max}

record: [estimate, one_compass, facing_ne, field]

run: {steps: 300}
