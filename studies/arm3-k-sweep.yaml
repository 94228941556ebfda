# The robust gain k of the three laws on the paper's arm (Section V-B), log-spaced from 10 to
# 1000 (the paper uses 100). `controller.*.k` is each variant's own k.
#   armbench study studies/arm3-k-sweep.yaml --out out/arm3-k
name: arm3-k-sweep
description: paper-arm3, k from 10 to 1000 (log-spaced) for proposed / proposed_known / song_huang
base: {preset: paper-arm3}
axes:
  - {name: k, paths: ["controller.*.k"], logspace: {start: 10, stop: 1000, count: 7}}
variants:
  - {label: proposed, controller: {proposed: {}}}
  - {label: proposed_known, controller: {proposed_known: {}}}
  - {label: song_huang, controller: {song_huang: {}}}
