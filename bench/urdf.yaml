# The paper's fault pattern on real arms from URDF: the Franka Panda
# (models/panda.urdf, Gaz et al. 2019) and the UR5 (models/ur5.urdf, UR's published parameters).
# Run: armbench bench bench/urdf.yaml [--junit FILE]   (ctest runs it as client.urdf_suite)
name: urdf
description: the proposed and known-direction laws on 7- and 6-DOF URDF arms under PLOE + bias faults
cases:
  # Panda, PLOE + bias jumping at t = 5 s: all three laws complete; the proposed law (dt = 2e-5,
  # the step-size study's choice) tracks best, the known-direction laws (k = 100) within 0.1 rad.
  - name: panda7
    preset: panda7-faults
    controllers: [proposed, proposed_known, song_huang]
    expect:
      - "*.diverged == 0"
      - proposed.max_abs_e_tail < 0.05
      - proposed_known.max_abs_e_tail < 0.1
      - song_huang.max_abs_e_tail < 0.1
      - proposed.max_abs_e_tail < proposed_known.max_abs_e_tail

  # UR5, PLOE + bias jumping at t = 2 s, dt = 2e-6 (its light flange): the known-direction laws
  # track to about 0.01 rad.
  - name: ur5
    preset: ur5-faults
    controllers: [proposed_known, song_huang]
    expect:
      - "*.diverged == 0"
      - proposed_known.max_abs_e_tail < 0.05
      - song_huang.max_abs_e_tail < 0.05

  # UR5, the proposed law (k = 50, σ1 = 0.01, ζ(0) = 5.5): it diverges at dt = 2e-6 (t ≈ 0.07 s)
  # and completes at 1e-6 with max_abs_e_tail 0.0248 rad, the same to 0.3% as at 5e-7 (0.0248):
  # its step bound lies in (1e-6, 2e-6), half the known-direction laws' (docs/choices.md).
  - name: ur5-proposed
    preset: ur5-faults
    controllers: [proposed]
    set: [options.dt=1e-6]
    expect:
      - "*.diverged == 0"
      - proposed.max_abs_e_tail < 0.05
