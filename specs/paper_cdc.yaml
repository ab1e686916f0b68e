# Section V of Mavridis et al. (CDC 2019) with the CDC paper's u_gamma parameters (its Fig. 5).
#
# Start: the paper gives none (it is only an asterisk in Fig. 5; docs/paper.md §5). We use
# [-4, 11]: in free space and well away from every ray M_i of eq. (29).
# Its angle to the nearest ray is 33.7° (M_O1) for goal A = [0, 0] and 37.9° (M_O1) for goal
# B = [3, 4]; starts such as [0, -12] (on M_O4 for goal A) or [-12, 6] (on M_O3) would sit on
# the measure-zero set where only the perpendicular term of eq. (29) repels.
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
  # The CDC paper's values, used as given and checked against eqs. (7)-(9) at the switch:
  # A: rho0 = 270 > (r_W + 0)^2 = 225, so (7) holds from anywhere in W; l = 0.8 ≥ ln(270)/7 = 0.7999,
  #    i.e. eq. (9) with τ = t_u - t_a = 7 and r = 1. B: l = 0.35 gives ln(332/4)/0.35 = 12.63 s of
  #    budget, so the paper computed it at the switch from the time left (docs/paper.md §5).
  phases:
    A: {rho0: 270, rho_inf: 1.0e-9, l: 0.8}
    B: {rho0: 332, rho_inf: 1.0e-9, l: 0.35}
robot: {max_speed: null}           # the paper's robot has no speed limit (its fields reach 12.8 m/s)
margin: 0.001                      # metres: every goal entered this deep, every set kept this far
simulation: {rtol: 1.0e-8, atol: 1.0e-10, max_step: 0.05}
planner: {hold_window: paper}     # Section V reads (33) as the paper writes it: t_e = 25 − 3 = 22
