# The engine on its own, no device: an angle sweeps the circle; a neural field tracks its
# population code and is decoded back; an LMS group learns online to map the code of the angle
# to the code of the angle + 90 degrees.
#
#   .venv/bin/python -c "from neurosim.network import load_network; from neurosim.engine import Engine;
#     e = Engine(load_network('scripts/demo_field.yaml')); e.run(2000); print(e.output('field_angle'))"
name: demo_field
description: signal -> population_code -> neural_field -> decode, and an LMS association learnt online
seed: 0

groups:
  # 0 .. 360 degrees in 720 ticks, then again: 0.5 degree per tick, slow enough for the field
  # (tau 5) to follow with a lag of about 5 degrees; 2000 ticks make 2.8 laps.
  angle: {type: signal, waveform: sawtooth, period: 720, amplitude: 360.0}
  # the same sweep 90 degrees ahead (90 .. 450; the code wraps it onto the circle): what LMS learns
  angle_ahead: {type: signal, waveform: sawtooth, period: 720, amplitude: 360.0, offset: 90.0}

  # 36 neurons, 10 degrees apart; sigma 20 degrees (2 neurons) so neighbouring codes overlap and
  # the population vector decodes exactly between neurons
  code: {type: population_code, size: 36, sigma: 20.0, circular: true}
  code_ahead: {type: population_code, size: 36, sigma: 20.0, circular: true}

  field:
    type: neural_field
    size: 36
    tau: 5.0         # fast enough to follow 0.5 deg/tick with a steady lag of about 5 degrees
    dt: 1.0          # dt / tau = 0.2: a stable Euler step
    h: -2.0          # resting level: f(h) = 0.0003, the field is silent without input
    beta: 4.0        # steep sigmoid: neurons are clearly on (u > 0.5) or off (u < -0.5)
    w_exc: 1.0       # local excitation sharpens the bump but cannot hold it alone: the field
    sigma_exc: 2.0   #   follows its input instead of remembering an old position (2 neurons = the code's width)
    w_global: 0.3    # global inhibition: one bump, 4-6 neurons wide, whatever the input's strength
  field_angle: {type: decode, size: 36, circular: true}

  # LMS: 36 outputs, rate 0.1 < 2 / |x|^2 = 2 / 3.5 (|x|^2 = sum_k exp(-d_k^2 / sigma^2) for this code),
  # so each presentation removes about a third of the error without overshooting
  assoc: {type: lms, size: 36, rate: 0.1}
  assoc_angle: {type: decode, size: 36, circular: true}

links:
  - {from: angle, to: code}
  - {from: angle_ahead, to: code_ahead}
  # weight 3: the stimulus peak (3) lifts the field from h = -2 well above threshold
  - {from: code, to: field, weight: 3.0}
  - {from: field, to: field_angle}
  # learnable one_to_all from the code; zeros at first, so assoc outputs nothing until it learns
  - {from: code, to: assoc, kind: one_to_all, learn: true, init: zeros}
  - {from: code_ahead, to: assoc, port: desired}
  - {from: assoc, to: assoc_angle}

record: [angle, field_angle, assoc, assoc_angle]

run: {steps: 2000}
