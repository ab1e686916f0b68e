# A 3-D world: reach A and circle it (in the plane of arrival), never enter B before, then
# reach B and converge; four spherical obstacles (Assumption 2 holds with r̄ > 0.5).
formula: "F[0, 20] G[0, 2] B & (!B U[0, 9] G[0, 2] A) & G !O1 & G !O2 & G !O3 & G !O4"
workspace: {radius: 12}
start: [-7, -6, 2]
regions:
  A: {center: [3, 2, 1], radius: 1, task: {circle: {speed: 1.5, direction: clockwise}}}
  B: {center: [-4, 5, -2], radius: 1.2, task: {converge: {gain: 1.0}}}
obstacles:
  O1: {center: [0, 0, 0], radius: 1.5}
  O2: {center: [-2, -2, 1], radius: 1}
  O3: {center: [-1, 4, 0], radius: 1.2}
  O4: {center: [4, -3, -1], radius: 1.5}
