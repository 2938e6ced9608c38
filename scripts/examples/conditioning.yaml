# Pavlovian conditioning, acquisition then extinction, by the Rescorla-Wagner rule (= LMS,
# Widrow-Hoff): dV = rate (US - V) CS. Two conditioned stimuli alternate, 20 ticks each: a tone
# (ticks 0-19 of every 40) and a light (ticks 20-39). Food (the US) comes only with the tone: the
# US is the tone gated by the food schedule (`product`). The conditioned response (the LMS output
# V = W [tone, light]) grows to the tone and stays at 0 to the light. In the extinction phase a
# `set:` switches the food schedule off (constant.value 1 -> 0): the tone is no longer followed by
# food and its response fades. Shows: product, concat, signal square waves, lms, run phases with set:.
#
#   neurosim run scripts/examples/conditioning.yaml
#   tests/test_examples.py::test_conditioning_acquires_and_extinguishes
name: conditioning
description: Rescorla-Wagner (LMS) acquisition of a conditioned response to a tone, then extinction
seed: 0

groups:
  # square waves are +-1: amplitude 0.5 and offset 0.5 make them 1 then 0 (period 40 ticks)
  tone: {type: signal, waveform: square, period: 40, amplitude: 0.5, offset: 0.5}    # 1 on ticks 0-19
  light: {type: signal, waveform: square, period: 40, amplitude: -0.5, offset: 0.5}  # 1 on ticks 20-39
  food: {type: constant, value: 1.0}          # the experimenter's schedule: 1 food with the tone, 0 none
  us: {type: product}                         # US = tone * food
  cs: {type: concat}                          # [tone, light]
  # rate 0.02: each tick of a tone trial removes 2 % of the error, so a trial of 20 ticks leaves
  # 0.98^20 = 67 % of it: the response reaches 1 - 0.67^n after n trials (0.87 after 5)
  response: {type: lms, size: 1, rate: 0.02}

links:
  - {from: tone, to: us, port: a}
  - {from: food, to: us, port: b}
  - {from: tone, to: cs, port: a}
  - {from: light, to: cs, port: b}
  - {from: cs, to: response, kind: one_to_all, learn: true, init: zeros}
  - {from: us, to: response, port: desired}

record: [tone, light, us, response]

run:
  phases:
    - {name: acquisition, steps: 400}                          # 10 tone trials with food
    - {name: extinction, steps: 400, set: {food: {value: 0.0}}}  # 10 tone trials without
  report:
    cr_end_of_acquisition: {output: response, reduce: max, phases: [acquisition]}
    cr_end_of_extinction: {output: response, reduce: last, phases: [extinction]}
