# One interprediction cell of Promethe's interprediction.script (the SPpPF block: "SP predicted
# from PF"; its groups and links are in docs/examples.md), translated by hand. Two sensory
# modalities, each a value in [0, 1] coded on 5 neurons (Promethe's
# f_extract_val_to_vector_non_circular); an LMS group (type
# 28) predicts the SP code from the PF code; the prediction error is split into its positive and
# negative parts (Error+ and Error-, type 0 neurons with +-1 links) and summed (|error|); a second
# LMS on a bias neuron learns the error's running mean (MerrorSPpPF: f_bias, learn_factor 0.05);
# "Abnormal" = [error - mean]^+ (novelty) and "Progress" = [mean - error]^+; both are summed with
# Promethe's norm 0.1 (modulation links with gain 0.1) into PF_Novelty and PF_Progress.
# The script's links as used here: type 3 with norme +-1 between groups of one size -> one_to_one
# `weight`; type 4 (norme 0, into an LMS) -> a learnable one_to_all from zeros; type 8 named
# learn_factor -> a `modulation` link into the LMS's modulation port (`gain` = its norme); type 5
# with a name -x.-y. (take neuron x, y) -> `select`; the norme of a sum -> a modulation `gain`.
# Here the two modalities are signals: SP = 1 - PF at first; at tick 600 a phase's `set:` changes
# the world (SP = PF): the prediction fails, novelty jumps, then the LMS relearns and the error
# falls below its remembered mean: progress.
#
# Not mapped (no neurosim counterpart, or not needed without a robot):
#   - f_recv / RT (type 29): values received from the robot over the network -> `signal` groups;
#   - the learn_factor of SPpPF (f_multiply of a speed's time derivative, f_sum_no_seuil - f_z-1,
#     norm 3): Promethe learns only while the robot moves; here SPpPF always learns (rate 0.1);
#   - the 10-neuron f_concatenation input of SPpPF (PF with the other modalities): only PF here;
#   - f_checkbox, f_display_image_activity (the GUI), f_debut / %fin, posx/posy, debug;
#   - ech_temps (Promethe's nested time scales): one time scale (every tick);
#   - seuil/alpha of type 0 groups: a relu (threshold 0) reproduces [x]^+.
#
#   neurosim run scripts/examples/interprediction.yaml
#   tests/test_examples.py::test_interprediction_novelty_then_progress
name: interprediction
description: Promethe interprediction cell SPpPF (LMS prediction, error, mean error, novelty, progress)
seed: 0

templates:
  # a value in [0, 1] on 5 neurons, 0.25 apart, overlapping (f_extract_val_to_vector_non_circular)
  code5: &code5 {type: population_code, size: 5, sigma: 0.25, range: [0.0, 1.0]}
  rectifier: &rect {type: neurons, size: 5, transfer: relu}     # Promethe type 0: [x]^+

groups:
  PF: {type: signal, waveform: sine, period: 100, amplitude: 0.5, offset: 0.5}
  SP: {type: signal, waveform: sine, period: 100, amplitude: -0.5, offset: 0.5}   # SP = 1 - PF
  PF_code: *code5
  SP_code: *code5
  # rate 0.1: below 2 / |x|^2 (|x|^2 <= 1.8 for this code): stable, converges in a few periods
  SPpPF: {type: lms, size: 5, rate: 0.1}
  SPpPFError+: *rect                      # [prediction - actual]^+
  SPpPFError-: *rect                      # [actual - prediction]^+
  SPpPFError: {type: neurons, size: 5}    # the sum of both: |error|, neuron by neuron
  f_bias: {type: constant, value: 1.0}
  # rate 1 times the learn_factor 0.05 of the script (below): the mean error over about 20 ticks
  MerrorSPpPF: {type: lms, size: 5, rate: 1.0}
  AbnormalSPpPF: *rect                    # [error - mean error]^+
  ProgressSPpPF: *rect                    # [mean error - error]^+
  PF_Novelty: {type: leaky_integrator, decay: 0.9}      # smoothed over ~10 ticks for the plots
  PF_Progress: {type: leaky_integrator, decay: 0.9}

links:
  - {from: PF, to: PF_code}
  - {from: SP, to: SP_code}
  - {from: PF_code, to: SPpPF, kind: one_to_all, learn: true, init: zeros}
  - {from: SP_code, to: SPpPF, port: desired}
  - {from: SPpPF, to: SPpPFError+}
  - {from: SP_code, to: SPpPFError+, weight: -1.0}
  - {from: SP_code, to: SPpPFError-}
  - {from: SPpPF, to: SPpPFError-, weight: -1.0}
  - {from: SPpPFError+, to: SPpPFError}
  - {from: SPpPFError-, to: SPpPFError}
  - {from: f_bias, to: MerrorSPpPF, kind: one_to_all, learn: true, init: zeros}
  - {from: SPpPFError, to: MerrorSPpPF, port: desired}
  - {from: f_bias, to: MerrorSPpPF, port: modulation, kind: modulation, gain: 0.05}   # learn_factor
  - {from: SPpPFError, to: AbnormalSPpPF}
  - {from: MerrorSPpPF, to: AbnormalSPpPF, weight: -1.0}
  - {from: MerrorSPpPF, to: ProgressSPpPF}
  - {from: SPpPFError, to: ProgressSPpPF, weight: -1.0}
  - {from: AbnormalSPpPF, to: PF_Novelty, kind: modulation, reduce: sum, gain: 0.1}    # norme 0.1
  - {from: ProgressSPpPF, to: PF_Progress, kind: modulation, reduce: sum, gain: 0.1}

record: [SPpPFError, MerrorSPpPF, PF_Novelty, PF_Progress]

run:
  phases:
    - {name: learn, steps: 600}
    - {name: changed, steps: 400, set: {SP: {amplitude: 0.5}}}     # the world changes: SP = PF
