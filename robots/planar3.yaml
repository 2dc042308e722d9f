# planar3 -- the experimental 3-DOF horizontal planar arm of the paper (Sec. 6, Fig. 1).
#
# Kinematics (paper, Eq. 35): three revolute joints about parallel vertical axes,
# l1 = l2 = l3 = 0.127 m, standard DH with a_i = l_i, alpha_i = 0.  The arm moves in
# the horizontal plane, so gravity is zero (paper, Sec. 6); friction is neglected
# (paper, Sec. 6), hence no `viscous` keys.  Task: end-effector X, Y (Eq. 35);
# subtask: the laser/camera tracer y_s = l1/2 + l2 c2 + l3 c23 (Eq. 38).
#
# Inertial data.  The paper gives no link data, only the lumped constants of Eq. 33
# (kg m^2): p1 = 0.0213, p2 = 0.0029, p3 = 0.0433, p4 = 0.0177, p5 = 0.0017,
# p6 = 0.0106, p7 = 0.0015.  The link data below are chosen so that the rigid-body
# mass matrix has exactly the structure of Eq. 33 and reproduces p3..p7.
# With m_i the mass, r_i the distance of the COM from joint i along the link and
# I_i the zz moment about the COM, the Lagrangian of a planar 3R arm gives
#   M11 = p1 c2 + p2 (c3 + c23) + p3,     M22 = p2 c3 + p4,
#   M12 = p6 c2 + p2 c3 + p7 c23 + p4,    M23 = p7 c3 + p5,
#   M13 = p7 (c3 + c23) + p5,             M33 = p5,
# where (l = l1 = l2 = l3)
#   p7 = m3 l r3                      p2 = 2 m3 l r3 = 2 p7
#   p6 = l (m2 r2 + m3 l)             p1 = 2 p6
#   p5 = I3 + m3 r3^2
#   p4 = I2 + m2 r2^2 + m3 l^2 + p5
#   p3 = I1 + m1 r1^2 + (m2 + m3) l^2 + p4.
# Note 1: the physics puts p5 in M13; the paper's printed M13 = p7 (c3 + c23) omits
#   it (see planar3_paper.yaml for the literal transcription).
# Note 2: the physics forces p1 = 2 p6 and p2 = 2 p7, so the printed p1 = 0.0213 and
#   p2 = 0.0029 cannot both hold exactly: here p1 = 0.0212 (-0.5 %), p2 = 0.0030 (+3.4 %).
# Choice: COM at mid-link for every link (r_i = l/2, i.e. com = [-l/2, 0, 0] in the
# distal DH frame) and m1 = 1 kg (link 1 enters only through I1 + m1 r1^2, so m1 is
# free).  Solving the five equations above for p3..p7:
#   m3 = 2 p7 / l^2                 = 0.1860 kg,   I3 = p5 - p7/2               = 0.00095 kg m^2
#   m2 = 2 (p6 - 2 p7) / l^2        = 0.9424 kg,   I2 = p4 - p5 - p6/2 - p7     = 0.0092 kg m^2
#   m1 = 1 kg (free),                              I1 = p3 - p4 - 2 p6 + 2 p7 - m1 l^2/4
#                                                                               = 0.003368 kg m^2
# (masses rounded to 4 significant digits).  Resulting constants, from the symgen-derived
# M fitted at random q (the fit residual is at round-off level, i.e. the structure
# is exact):
#   p1 = 0.021200 (-0.47 %), p2 = 0.0030000 (+3.45 %), p3 = 0.043300 (0.00 %),
#   p4 = 0.017700 (0.00 %), p5 = 0.0017000 (0.00 %), p6 = 0.010600 (0.00 %),
#   p7 = 0.0015000 (0.00 %)   [deviations from the printed values].
# Caveat: the paper's constants imply large moments about the COM -- radii of
# gyration sqrt(I_i/m_i) = 0.058, 0.099, 0.071 m, against l/sqrt(12) = 0.037 m for a
# bare bar -- i.e. bodies much wider than a slender bar (hubs, motor housings,
# brackets).  No choice of COM positions inside the links avoids this: with all mass
# between the joints of a zero-width link, I_i + m_i r_i^2 <= l m_i r_i, which
# p4 and p5 violate.  The zz values are therefore "equivalent" values that reproduce
# the paper's model; xx and yy (irrelevant to the planar dynamics) are set for a link
# elongated along x: yy = zz, xx = zz/10 (positive definite, triangle inequality holds).
name: planar3
description: >-
  3-DOF horizontal planar arm of the paper's experiment (Sec. 6), links chosen to
  reproduce the mass-matrix constants p3..p7 of Eq. 33; no gravity, no friction.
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
# Controller at the paper's 1 kHz.  alpha, Kr and Gamma are the gains `symgen tune
# robots/planar3.yaml` proposes (docs/gains.md: a 1 Hz task bandwidth, each gain holding up
# to >= 4x its value at 1 kHz over check's configuration sample); `symgen check` passes them.
# The paper's printed Sec. 6 gains (alpha = 90 diag(1.2, 1.1, 1), K_r = 45 diag(1.2, 1.1, 1),
# Gamma = 1e-4 I) are unstable at 1 kHz on this arm's M, which has no drive train
# (K_r dt / lambda_min(M) ~ 40 >> 2): they are kept in planar3_paper.yaml, the paper's case,
# which `symgen check` fails, and in planar3_drive.yaml, whose drive train makes them hold.
# The motors' rated torque, 78.2 mN m, is NOT set as torque_limit here: the default arm runs
# unsaturated, and the saturated case is studied with an explicit limit (docs/simulation.md).
controller:
  dt: 0.001
  alpha: 6.283185307179586
  Kr: [2.1890085800032555, 1.4703622687442595, 0.16999984999999995]
  Gamma: 0.0034912385210516166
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
