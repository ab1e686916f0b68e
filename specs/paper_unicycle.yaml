# Section V's world (specs/paper.yaml) flown by a differential-drive robot (unicycle): state (x, y, θ),
# inputs v and ω with |v| ≤ 5 m/s and |ω| ≤ 20 rad/s. The point ℓ = 0.05 ahead of the axle follows
# the same vector fields (the near-identity diffeomorphism), so every set is grown by
# ℓ + radius + margin = 0.05 + 0.03 + 0.03 and every goal is aimed 0.03 + ℓ deep; the checker sees
# the body centre. B's centre is 0.1623 from O1's surface: the body fits with 0.05 to spare.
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
robot: {radius: 0.03, max_speed: 5, model: unicycle, lookahead: 0.05, max_turn_rate: 20}
margin: 0.03                       # metres: every goal entered this deep, every obstacle kept this far
simulation: {rtol: 1.0e-8, atol: 1.0e-10, max_step: 0.05}
