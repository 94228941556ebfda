options.duration=0.2
preset: paper-arm3
set:
  - controller.proposed.k=50
  - faults.polarity=negative
