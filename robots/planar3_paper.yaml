# planar3_paper -- the paper's case: its printed model and its printed gains (Sec. 6).
#
# `symgen check` FAILS this file, on purpose, for two reasons it names:
#   * sampled_data: the printed gains (alpha = 90 diag(1.2, 1.1, 1), K_r = 45 diag(1.2, 1.1, 1),
#     Gamma = 1e-4 I at 1 kHz) are unstable at dt = 1 ms on this arm's M, which has no drive
#     train: the line names K_r, the worst configuration and the largest K_r that holds
#     (docs/gains.md); `symgen simulate` diverges within 0.05 s.  With a drive train they hold
#     (planar3_drive.yaml); `symgen tune robots/planar3_paper.yaml -o OUT.yaml` proposes gains
#     that hold, and planar3.yaml (the Quick start's arm) carries them;
#   * hand_property2, hand_christoffel: the printed Vm (Eq. 34) is not the Christoffel form
#     of the printed M (Eq. 33), below.
#
# Kinematics, task and subtask as in planar3.yaml (paper Sec. 6, Eqs. 35 and 38);
# links are the same as planar3.yaml (see the derivation there).  The `model:` block
# is a literal transcription of the paper's printed Eq. 33 (M) and Eq. 34 (Vm) with
# the printed constants p1..p7 (kg m^2), including what look like misprints:
#   * M13 is printed as p7 (c3 + c23), without the constant p5 that the rigid-body
#     physics gives (planar3.yaml has M13 = p7 (c3 + c23) + p5);
#   * p1 = 0.0213 and p2 = 0.0029 are not exactly 2 p6 and 2 p7 as the physics implies;
#   * the Vm entries are copied as printed, even where they are not the Christoffel
#     form of the printed M (e.g. Vm23 = -p2 s3 qd1 - p7 s3 qd3).
# s_i = sin(q_i), c_i = cos(q_i), s23 = sin(q2 + q3), c23 = cos(q2 + q3); the paper's
# theta_i, theta-dot_i are q_i, qd_i here.  Gravity is not modelled (horizontal arm),
# so G = 0.  symgen uses this file to test whether the printed Vm satisfies
# Property 2 (skew symmetry of dM/dt - 2 Vm) and is the Christoffel form of M.
name: planar3_paper
description: >-
  The paper's case: its printed 3-DOF planar model (Eqs. 33, 34) transcribed literally and
  its printed Sec. 6 gains at 1 kHz (check fails both); kinematics, task, subtask and links as planar3.
convention: standard
gravity: [0, 0, 0]
constants:
  l1: 0.127
  l2: 0.127
  l3: 0.127
joints:
  - {type: revolute, a: l1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: l2, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: l3, alpha: 0, d: 0, theta: 0}
links:
  - mass: 1.0
    com: ["-l1/2", 0, 0]
    inertia: {xx: 0.0003368, yy: 0.003368, zz: 0.003368, xy: 0, xz: 0, yz: 0}
  - mass: 0.9424
    com: ["-l2/2", 0, 0]
    inertia: {xx: 0.00092, yy: 0.0092, zz: 0.0092, xy: 0, xz: 0, yz: 0}
  - mass: 0.186
    com: ["-l3/2", 0, 0]
    inertia: {xx: 0.000095, yy: 0.00095, zz: 0.00095, xy: 0, xz: 0, yz: 0}
task: [ee_x, ee_y]
subtasks:
  - name: tracer
    expr: "l1/2 + l2*cos(q2) + l3*cos(q2 + q3)"
model:
  # Printed constants, paper Sec. 6 (kg m^2).
  parameters: {p1: 0.0213, p2: 0.0029, p3: 0.0433, p4: 0.0177, p5: 0.0017, p6: 0.0106, p7: 0.0015}
  # Eq. 33 as printed (symmetric: M21 = M12, M31 = M13, M32 = M23).
  M:
    - ["p1*cos(q2) + p2*(cos(q3) + cos(q2 + q3)) + p3",
       "p6*cos(q2) + p2*cos(q3) + p7*cos(q2 + q3) + p4",
       "p7*(cos(q3) + cos(q2 + q3))"]
    - ["p6*cos(q2) + p2*cos(q3) + p7*cos(q2 + q3) + p4",
       "p2*cos(q3) + p4",
       "p7*cos(q3) + p5"]
    - ["p7*(cos(q3) + cos(q2 + q3))",
       "p7*cos(q3) + p5",
       "p5"]
  # Eq. 34 as printed.
  Vm:
    - ["-(p1*sin(q2) + p2*sin(q2 + q3))*qd2 - p2*(sin(q3) + sin(q2 + q3))*qd3",
       "-(p6*sin(q2) + p7*sin(q2 + q3))*qd2 - p2*(sin(q3) + sin(q2 + q3))*qd3",
       "-p7*(sin(q3) + sin(q2 + q3))*qd3"]
    - ["(p6*sin(q2) + p7*sin(q2 + q3))*qd1",
       "-p2*sin(q3)*qd3",
       "-p2*sin(q3)*qd1 - p7*sin(q3)*qd3"]
    - ["p7*(sin(q3) + sin(q2 + q3))*qd1",
       "p2*sin(q3)*qd1 + p7*sin(q3)*qd2",
       "0"]
  G: [0, 0, 0]
# Controller of the paper's experiment as printed (Sec. 6): alpha = 90 diag(1.2, 1.1, 1),
# K_r = 45 diag(1.2, 1.1, 1), Gamma = 1e-4 I, 1 kHz (the header: `symgen check` fails them).
controller:
  dt: 0.001
  alpha: [108, 99, 90]
  Kr: [54, 49.5, 45]
  Gamma: 1.0e-4
  # The paper's model has no off-axis first moments (MY2 = MY3 = 0 known), and its
  # phi-hat(0) = 1e-3 [20, 2, 40, 10, 1, 10, 1] maps onto the other five base parameters
  # through p6 = l MX2R, p7 = l MX3R, p5 = ZZ3R + 2 l MX3R, p4 = ZZ2R + p5 + 2 p6,
  # p3 = ZZ1R + p4 (README); it satisfies p1 = 2 p6 and p2 = 2 p7 exactly.
  known_parameters: [MY2, MY3]
  phi0: {ZZ1R: 0.030, MX2R: "0.010/l2", ZZ2R: -0.011, MX3R: "0.001/l3", ZZ3R: -0.001}
# Experiment of the paper's Sec. 6: theta(0) = [0, pi/2, pi/3], at rest; x_d of
# Eq. (37); y_d = 0 for the tracer (Eq. 38).
simulation:
  q0: [0, "pi/2", "pi/3"]
  qd0: [0, 0, 0]
  duration: 60
  task:
    - "0.017 + 0.02*sin(0.1*t)*(1 - exp(-0.1*t))"
    - "0.1905 - 0.02*cos(0.1*t)*(1 - exp(-0.1*t))"
  subtasks: [0]
  settle_time: 10
