# planar3_paper -- check case: the paper's printed model of its 3-DOF experimental arm.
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
  The paper's printed 3-DOF planar model (Eqs. 33, 34) transcribed literally, as a
  check case; kinematics, task, subtask and links as planar3.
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
