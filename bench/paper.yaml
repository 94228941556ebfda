# The paper's claims (Zhou, Huang & Song), checked on the presets with the paper's parameters.
# Run: armbench bench bench/paper.yaml [--junit FILE]   (ctest runs it as client.paper_suite)
#
# An expectation compares LABEL.METRIC (RunSummary metrics, plus completed/diverged) with a number
# or another run's metric; "*" stands for every run of the case.
name: paper
description: armbench reproduces the paper's numerical example (Section IV-B, Figs. 1-4) and arm study (Section V-B, Figs. 5-10)
cases:
  # Section IV-B: the 2-D MIMO example with b = +1; the unknown-direction law converges.
  - name: mimo2
    preset: paper-mimo2
    controllers: [proposed]
    expect:
      - "*.diverged == 0"
      - proposed.max_abs_e_tail < 0.005

  # The same with reversed actuators (b = -1), the same controller parameters.
  - name: mimo2-reversed
    preset: paper-mimo2-reversed
    controllers: [proposed]
    expect:
      - "*.diverged == 0"
      - proposed.max_abs_e_tail < 0.005

  # Section V-B: the 3-DOF arm under PLOE + bias faults jumping at t = 5 s. The proposed law
  # tracks asymptotically; after the fault, the known-direction law (ru2) with an integrable nu(t)
  # and the ||s|| term tracks better than the Song-Huang 2016 baseline.
  - name: arm3
    preset: paper-arm3
    controllers: [proposed, proposed_known, song_huang]
    expect:
      - "*.diverged == 0"
      - proposed.max_abs_e_tail < 0.005
      - proposed_known.rms_e_post_fault < song_huang.rms_e_post_fault
