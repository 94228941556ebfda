
preset: paper-arm3
options: {duration: 0.5}
