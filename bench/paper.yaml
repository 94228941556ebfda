# The paper's claims (Zhou, Huang & Song), checked on the presets with the paper's parameters.
# Run: armbench bench bench/paper.yaml [--junit FILE]   (ctest: client.readme_quick_start)
#
# An expectation compares two sides, each arithmetic over numbers and LABEL.METRIC (RunSummary
# metrics, plus completed/diverged); "*" stands for every run of the case. A study case reads its
# study's per-variant statistics (failure_rate, METRIC_median, ...). See client/suite.h.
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
      # Assumption 4 with the paper's alpha (exa2), measured at every control tick: it holds
      # (smallest margin 0.0083, just before the jump at t = 3 s).
      - proposed.controllability_fail_fraction == 0
      - proposed.controllability_min_margin > 0.0078
      - proposed.controllability_min_margin < 0.0088
      # the adaptive states stay bounded: zeta settles inside the lobe (5, 15) of hbar
      - proposed.max_zeta < 15

  # Section IV-B: with alpha = I (g*rho + rho*g', the traditional condition) it fails from the
  # jump at t = 3 s on (6 s are enough to see it).
  - name: mimo2-alpha-identity
    preset: paper-mimo2
    controllers: [proposed]
    set: [options.controllability.alpha=identity, options.duration=6]
    expect:
      - proposed.controllability_first_violation_time > 2.999
      - proposed.controllability_first_violation_time < 3.001
      - proposed.controllability_min_margin < -0.1
      # of the 6 s (0.53 of the 20 s run)
      - proposed.controllability_fail_fraction > 0.167
      - proposed.controllability_fail_fraction < 0.177

  # The same with reversed actuators (b = -1), the same controller parameters. The laws that
  # assume the control direction (ru2 and Song-Huang) turn into positive feedback and diverge:
  # what the Nussbaum gain is for.
  - name: mimo2-reversed
    preset: paper-mimo2-reversed
    controllers: [proposed, proposed_known, song_huang]
    expect:
      - proposed.diverged == 0
      - proposed.max_abs_e_tail < 0.005
      - proposed.controllability_fail_fraction == 0
      - proposed.controllability_min_margin > 0.0078
      - proposed.controllability_min_margin < 0.0088
      # zeta settles inside the lobe [0, 5) of hbar
      - proposed.max_zeta < 5
      - proposed_known.diverged == 1
      - song_huang.diverged == 1

  # The unknown-direction law over 50 random fault times in [0.5, 5) s (reversed actuators,
  # 6 s runs): it fails in at most 2% of them.
  - name: mimo2-reversed-fault-times
    study: ../studies/mimo2-fault-times.yaml
    set:
      - base.options.duration=6
      - axes.0.values=[negative]
      - monte_carlo.samples=50
      - "monte_carlo.distributions.0.uniform={low: 0.5, high: 5}"
      - "variants=[{label: proposed, controller: {proposed: {}}}]"
    expect:
      - proposed.failure_rate <= 0.02
      - proposed.max_abs_e_tail_p95 < 0.01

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
      # The asymptotic law's post-fault error is an order of magnitude below the baseline's.
      - proposed.rms_e_post_fault < 0.1 * song_huang.rms_e_post_fault
      # A finding (docs/choices.md): with the paper's alpha (Alpha), the Table I arm's M(q) and
      # g = M^-1, alpha*g*rho + rho*g'*alpha is NOT positive definite throughout: its smallest
      # eigenvalue dips to -0.0107 between t = 1.37 and 3.07 s of the proposed run.
      - proposed.controllability_min_margin < -0.0102
      - proposed.controllability_min_margin > -0.0112
      - proposed.controllability_first_violation_time > 1.35
      - proposed.controllability_first_violation_time < 1.39
      - proposed.controllability_last_violation_time > 3.05
      - proposed.controllability_last_violation_time < 3.09

  # Section V-B: with alpha = I the condition fails after the fault (first at t = 6.98 s).
  - name: arm3-alpha-identity
    preset: paper-arm3
    controllers: [proposed]
    set: [options.controllability.alpha=identity, options.duration=8]
    expect:
      - proposed.controllability_first_violation_time > 6.96
      - proposed.controllability_first_violation_time < 7.00
