# A TurtleBot 3 sized base (Burger: radius 0.105 m, 0.22 m/s, 2.84 rad/s) in a lab: Section V's world
# (Table I) at half scale, a 7.5 m workspace radius, and Section V's mission with its times scaled to
# the robot's speed (lab_robot.mitl). The robot runs its controller at Nav2's default 20 Hz, with a
# pose one tick (50 ms) old and up to 1 cm off; every plan keeps 5 cm from the obstacles (docs/robot.md).
spec: lab_robot.mitl
workspace: {radius: 7.5}
start: [-2, 5.5]
regions:
  A: {center: [0, 0], radius: 0.5, task: {circle: {speed: 0.1, direction: clockwise}}}
  # B overlaps O1 and O2, as the paper's does (its centre moved 0.2 m off O1, for the body to fit there)
  B: {center: [1.7, 1.8], radius: 1, task: {converge: {gain: 0.1667}}}   # 2·sqrt(1)/0.1667 = 12 s = tb
obstacles:
  O1: {center: [0, 2.5], radius: 1.5}
  O2: {center: [3, 1.5], radius: 1}
  O3: {center: [-3, 1.5], radius: 1}
  O4: {center: [0, -3.5], radius: 1.5}
  O5: {center: [3, -2.5], radius: 1}
  O6: {center: [-3, -2.5], radius: 1}
  O7: {center: [5, 0], radius: 1}
  O8: {center: [-5, 0], radius: 1}
  O9: {center: [1.5, -0.45], radius: 1}
  O10: {center: [-1.5, -0.45], radius: 1}
robot:
  model: unicycle
  radius: 0.105
  max_speed: 0.22
  max_turn_rate: 2.84
  lookahead: 0.05
  control_rate: 20              # Hz: Nav2's controller_frequency default
  latency: 0.05                 # s: one tick from the pose's stamp to the command acting
  localization_noise: 0.01      # m
margin: 0.05                    # metres: every goal entered this deep, every set kept this far
