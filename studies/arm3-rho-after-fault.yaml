# The residual effectiveness ρ after the fault × the controller on the paper's arm (Section V-B):
# how much actuator loss each law tolerates. Every actuator's ρ after the jump is held at the
# swept constant (the preset's ρ before the jump and its ε are kept).
#   armbench study studies/arm3-rho-after-fault.yaml --out out/arm3-rho
name: arm3-rho-after-fault
description: paper-arm3, ρ after the fault (all three actuators) × proposed / proposed_known / song_huang
base: {preset: paper-arm3}
axes:
  # The fault time (one value; tests move it earlier with --set axes.0.values=[0.5]): the
  # preset's parameter, to which every actuator's segment times are bound.
  - {name: t_fault, paths: [params.t_fault], values: [5]}
  - name: rho_after
    paths: [faults.actuators.0.segments.1.rho, faults.actuators.1.segments.1.rho,
            faults.actuators.2.segments.1.rho]
    values: [0.05, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
variants:
  - {label: proposed, controller: {proposed: {}}}
  - {label: proposed_known, controller: {proposed_known: {}}}
  - {label: song_huang, controller: {song_huang: {}}}
