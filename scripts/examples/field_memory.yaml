# Working memory in a dynamic neural field (Amari 1977; Schoener's DFT): a cue at 90 degrees is
# shown for 10 ticks only (a `signal` pulse gating a population code with `product`); the field's
# lateral excitation then holds a self-sustained bump at 90 degrees long after the cue is gone. A
# weak distractor at 270 degrees later on is ignored (the bump's inhibition keeps it below
# threshold). At tick 250 a phase's `set:` weakens the lateral excitation and the memory fades.
# Shows: signal pulse, product (gating), neural_field lateral parameters and noise.
#
#   neurosim run scripts/examples/field_memory.yaml
#   tests/test_examples.py::test_field_memory_holds_the_cue
name: field_memory
description: a transient cue makes a bump that persists in a neural field (working memory)
seed: 0

groups:
  where: {type: constant, value: 90.0}                 # the cue's position, degrees
  code: {type: population_code, size: 36, sigma: 20.0, circular: true}   # 10 degrees a neuron
  # the cue is on for ticks 20 .. 29 only, with amplitude 4: enough to lift u from h = -2 above 0
  cue: {type: signal, waveform: pulse, start: 20, duration: 10, amplitude: 4.0}
  gated: {type: product}                               # code * cue: the stimulus, 0 outside 20 .. 29
  # a weak distractor at 270 degrees, ticks 150 .. 169, amplitude 1.5: alone it would not create a
  # bump (h + 1.5 < 0), and the remembered bump's inhibition keeps it lower still
  where2: {type: constant, value: 270.0}
  code2: {type: population_code, size: 36, sigma: 20.0, circular: true}
  distractor: {type: signal, waveform: pulse, start: 150, duration: 20, amplitude: 1.5}
  gated2: {type: product}
  memory:
    type: neural_field
    size: 36
    tau: 10.0
    h: -2.0          # resting level: silent without input
    beta: 4.0
    # self-sustained regime: a bump's own excitation (w_exc times about 2.5 sigma_exc active
    # neurons) is larger than |h| while the surround inhibition keeps it from spreading
    w_exc: 2.0
    sigma_exc: 2.0
    w_inh: 0.5
    sigma_inh: 8.0
    w_global: 0.05
    noise: 0.05      # small noise: the bump must survive it
  decoded: {type: decode, size: 36, circular: true}

links:
  - {from: where, to: code}
  - {from: code, to: gated, port: a}
  - {from: cue, to: gated, port: b}                    # (1,): a scalar gate
  - {from: gated, to: memory}
  - {from: where2, to: code2}
  - {from: code2, to: gated2, port: a}
  - {from: distractor, to: gated2, port: b}
  - {from: gated2, to: memory}                         # summed with the cue into the field's input
  - {from: memory, to: decoded}

record: [cue, memory, memory.u, decoded]

run:
  phases:
    - {name: remember, steps: 250}
    # weaker lateral excitation from tick 250: the bump no longer sustains itself and fades
    - {name: forget, steps: 50, set: {memory: {w_exc: 1.0}}}
