# A patrol of two regions, issue 19's example: A and B each at least every 20 s for a minute.
# A → B is 8.3 m; a tour at max_speed 1 takes 16.6 s of each 20 s period. The planner flies it as a
# timetable (mitlnav/plan/patrol.py): 7 visits, the run ends at the formula's horizon, t = 80 s.
formula: "G[0, 60] F[0, 20] A & G[0, 60] F[0, 20] B"
workspace: {radius: 12}
start: [0, -6]
regions:
  A: {center: [-5, 0], radius: 1}
  B: {center: [5.3, 0], radius: 1}
obstacles:
  O1: {center: [0, 5], radius: 1.5}
robot: {max_speed: 1}
