# Section V's world (specs/paper.yaml) flown by a real robot: a body of radius 0.05 m, a speed limit
# of 5 m/s and a guaranteed robustness of 0.05 m. Every set is grown by radius + margin = 0.1 for the
# controllers (B's centre is only 0.1623 from O1's surface, and A's rim 0.132 from O9 and O10, so
# this is demanding), every goal is entered 0.05 deep, and u_γ's parameters are chosen per leg so
# that the nominal field respects the limit (eqs. 7–9, 15).
spec: paper.mitl
workspace: {radius: 15}            # W = {q : ||q|| < 15} (Section V)
start: [-4, 11]
regions:
  A: {center: [0, 0], radius: 1, task: {circle: {speed: 2, direction: clockwise}}}
  # k_b = (2/3)·sqrt(2) converges from B's boundary in 2·sqrt(r_b)/k_b = 3 s = t_b.
  B: {center: [3, 4], radius: 2, task: {converge: {gain: 0.9428090415820634}}}
obstacles:                         # Table I: all ten (the text's "J = {1,...,5}" is a typo)
  O1: {center: [0, 5], radius: 3}
  O2: {center: [6, 3], radius: 2}
  O3: {center: [-6, 3], radius: 2}
  O4: {center: [0, -7], radius: 3}
  O5: {center: [6, -5], radius: 2}
  O6: {center: [-6, -5], radius: 2}
  O7: {center: [10, 0], radius: 2}
  O8: {center: [-10, 0], radius: 2}
  O9: {center: [3, -0.9], radius: 2}
  O10: {center: [-3, -0.9], radius: 2}
controller:
  k: 1                             # the paper never states k (docs/paper.md §5)
  # delta: the paper's δ = 10 violates Prop. 5, which needs 0 < δ < r̄, and r̄ = 0.4602 for
  # Table I (binding pair O2–O9). auto = 0.9·min(r̄, clearance of the goal centre) per mode;
  # for goal B that is 0.9 · 0.1623 (x_b = [3, 4] is 0.1623 from O1's surface).
  delta: auto
robot: {radius: 0.05, max_speed: 5}
margin: 0.05                       # metres: every goal entered this deep, every obstacle kept this far
simulation: {rtol: 1.0e-8, atol: 1.0e-10, max_step: 0.05}
