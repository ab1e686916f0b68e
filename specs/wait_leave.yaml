# World for wait_leave.mitl: the fig2 world (wait, leave and done outside every set avoided later).
spec: wait_leave.mitl
workspace: {radius: 10}
start: [6, -6]
regions:
  A: {center: [4, 2], radius: 1, task: {circle: {speed: 1.5, direction: counterclockwise}}}
  B: {center: [-4, 3], radius: 1, task: {converge: {gain: 0.9428090415820634}}}
  C: {center: [-2, -5], radius: 1.2}
obstacles:
  O1: {center: [0, 0], radius: 1.5}
  O2: {center: [1, 5], radius: 1}
robot: {max_speed: 3}              # the leave leg (out of A, wherever its circle left the robot, in 1 s) needs 2.4 m/s
