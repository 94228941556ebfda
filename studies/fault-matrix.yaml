# The laws against the fault classes beyond the paper's (af), on the paper's arm (docs/faults.md):
# each class's preset at two severities (params.severity: 1 mild, 2 severe; every class preset
# binds its magnitudes to it), 10 s runs with the fault at t_fault = 5 s. The matrix figures
# (DIR/<metric>/matrix_<metric>_severity_<s>.png) show a row per law, a column per fault class,
# a failed run's cell grey with its end reason; bench/faults.yaml pins which law survives which.
#   armbench study studies/fault-matrix.yaml --out out/fault-matrix
name: fault-matrix
description: paper-arm3, 6 laws x 7 fault classes x 2 severities, 10 s, fault at 5 s
base: {preset: paper-arm3-stuck}
set: [options.duration=10]
axes:
  - name: fault
    paths: [preset]
    values: [paper-arm3-stuck, paper-arm3-float, paper-arm3-hard-over, paper-arm3-delay,
             paper-arm3-noise, paper-arm3-bias, paper-arm3-payload]
  - {name: severity, paths: [params.severity], values: [1, 2]}
variants:
  - {label: proposed, controller: {proposed: {}}}
  - {label: proposed_known, controller: {proposed_known: {}}}
  - {label: song_huang, controller: {song_huang: {}}}
  - {label: pd, controller: {pd: {}}}
  - {label: computed_torque, controller: {computed_torque: {}}}
  - {label: sliding_mode, controller: {sliding_mode: {}}}
