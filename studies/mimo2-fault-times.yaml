# 100 random fault times on the paper's MIMO example (Section IV-B), with the actuators' control
# direction as given (b = +1) and reversed (b = -1): the proposed unknown-direction law with the
# same parameters in both, against the known-direction law (ru2), which assumes b = +1.
#   armbench study studies/mimo2-fault-times.yaml --out out/mimo2-fault-times
name: mimo2-fault-times
description: paper-mimo2, 100 fault times uniform in [0.5, 15) s, b = ±1, proposed vs proposed_known
base: {preset: paper-mimo2}
axes:
  - {name: polarity, paths: [faults.polarity], values: [positive, negative]}
monte_carlo:
  samples: 100
  seed: 20261216
  distributions:
    # The preset's parameter, to which both actuators' segment times are bound.
    - {name: t_fault, paths: [params.t_fault], uniform: {low: 0.5, high: 15}}
variants:
  - {label: proposed, controller: {proposed: {}}}
  - {label: proposed_known, controller: {proposed_known: {}}}
