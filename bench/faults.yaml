# What studies/fault-matrix.yaml shows, pinned: which laws survive which fault class on the
# paper's arm (paper-arm3, t_fault = 5 s). The matrix runs 10 s; these cases run 7 s (2 s after
# the fault: every divergence of the matrix comes within 0.35 s of its fault, the delay's at
# once), the severe classes with every law and the mild ones with the proposed law, the only law
# the matrix sees fail.
#   armbench bench bench/faults.yaml            (ctest: client.fault_suite)
#
# Found: the unknown-direction law (proposed) rides out every class at severity 1 but diverges at
# severity 2 under a stuck joint (0.4 s), a floating actuator (0.4 s), a 20 ms hard-over and a
# 100 us delay: its Nussbaum gain is driven far out of its stabilising lobe while the actuator
# does not obey (the divergence cause names the discrete loop gain at dt = 1e-5 s). The
# known-direction laws (proposed_known, song_huang), pd, computed torque and sliding mode survive
# every class at both severities.
name: faults
description: the fault matrix's survivals and failures, pinned (paper-arm3, 7 s, fault at 5 s)
cases:
  - name: stuck-severe
    preset: paper-arm3-stuck
    controllers: [proposed, proposed_known, song_huang, pd, computed_torque, sliding_mode]
    set: [params.severity=2, options.duration=7]
    expect:
      - proposed.diverged == 1
      - proposed_known.diverged == 0
      - song_huang.diverged == 0
      - pd.diverged == 0
      - computed_torque.diverged == 0
      - sliding_mode.diverged == 0
  - name: float-severe
    preset: paper-arm3-float
    controllers: [proposed, proposed_known, song_huang, pd, computed_torque, sliding_mode]
    set: [params.severity=2, options.duration=7]
    expect:
      - proposed.diverged == 1
      - proposed_known.diverged == 0
      - song_huang.diverged == 0
      - pd.diverged == 0
      - computed_torque.diverged == 0
      - sliding_mode.diverged == 0
  - name: hard-over-severe
    preset: paper-arm3-hard-over
    controllers: [proposed, proposed_known, song_huang, pd, computed_torque, sliding_mode]
    set: [params.severity=2, options.duration=7]
    expect:
      - proposed.diverged == 1
      - proposed_known.diverged == 0
      - song_huang.diverged == 0
      - pd.diverged == 0
      - computed_torque.diverged == 0
      - sliding_mode.diverged == 0
  - name: delay-severe
    preset: paper-arm3-delay
    controllers: [proposed, proposed_known, song_huang, pd, computed_torque, sliding_mode]
    set: [params.severity=2, options.duration=7]
    expect:
      - proposed.diverged == 1
      - proposed_known.diverged == 0
      - song_huang.diverged == 0
      - pd.diverged == 0
      - computed_torque.diverged == 0
      - sliding_mode.diverged == 0
  - name: noise-severe
    preset: paper-arm3-noise
    controllers: [proposed, proposed_known, song_huang, pd, computed_torque, sliding_mode]
    set: [params.severity=2, options.duration=7]
    expect:
      - "*.diverged == 0"
  - name: bias-severe
    preset: paper-arm3-bias
    controllers: [proposed, proposed_known, song_huang, pd, computed_torque, sliding_mode]
    set: [params.severity=2, options.duration=7]
    expect:
      - "*.diverged == 0"
  - name: payload-severe
    preset: paper-arm3-payload
    controllers: [proposed, proposed_known, song_huang, pd, computed_torque, sliding_mode]
    set: [params.severity=2, options.duration=7]
    expect:
      - "*.diverged == 0"
  - name: stuck-mild
    preset: paper-arm3-stuck
    controllers: [proposed]
    set: [options.duration=7]
    expect:
      - proposed.diverged == 0
  - name: float-mild
    preset: paper-arm3-float
    controllers: [proposed]
    set: [options.duration=7]
    expect:
      - proposed.diverged == 0
  - name: hard-over-mild
    preset: paper-arm3-hard-over
    controllers: [proposed]
    set: [options.duration=7]
    expect:
      - proposed.diverged == 0
  - name: delay-mild
    preset: paper-arm3-delay
    controllers: [proposed]
    set: [options.duration=7]
    expect:
      - proposed.diverged == 0
  - name: noise-mild
    preset: paper-arm3-noise
    controllers: [proposed]
    set: [options.duration=7]
    expect:
      - proposed.diverged == 0
  - name: bias-mild
    preset: paper-arm3-bias
    controllers: [proposed]
    set: [options.duration=7]
    expect:
      - proposed.diverged == 0
  - name: payload-mild
    preset: paper-arm3-payload
    controllers: [proposed]
    set: [options.duration=7]
    expect:
      - proposed.diverged == 0
