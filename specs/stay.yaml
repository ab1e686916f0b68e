# World for stay.mitl: a 2-D sphere world with separated obstacles (Assumption 2, Prop. 5).
spec: stay.mitl
workspace: {radius: 10}
start: [6, -6]
regions:
  A: {center: [4, 2], radius: 1, task: {circle: {speed: 1.5, direction: counterclockwise}}}
  B: {center: [-4, 3], radius: 1, task: {converge: {gain: 0.9428090415820634}}}
  C: {center: [-2, -5], radius: 1.2}
obstacles:
  O1: {center: [0, 0], radius: 1.5}
  O2: {center: [1, 5], radius: 1}
robot: {max_speed: 6}              # the leg A → B (around O1, 2 s) needs some 5 m/s: above the 2 m/s default
