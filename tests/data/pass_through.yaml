# A straight pass through obstacle O1 between two samples (issue: geometric interpolation).
formula: G !O1
workspace: {radius: 10}
start: [-4, 0]
regions: {}
obstacles:
  O1: {center: [0, 0], radius: 1.5}
