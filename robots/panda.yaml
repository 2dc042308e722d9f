# panda -- Franka Emika Panda, 7 revolute joints, modified (Craig) DH convention.
#
# Kinematics: Franka's published modified-DH table (Franka Control Interface docs,
# "Robot and interface specifications"): a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088],
# d = [0.333, 0, 0.316, 0, 0.384, 0, 0], alpha = [0, -pi/2, pi/2, pi/2, -pi/2, pi/2,
# pi/2] (rows give Craig's a_{i-1}, alpha_{i-1}), no joint offsets.  The flange
# (d = 0.107 along z7) is the tool offset [0, 0, 0.107]; it lies on axis 7, so the
# position task does not depend on q7.  No hand/gripper is included.
#
# Inertial data: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca,
# "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of Feasible
# Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4):4147-4154, 2019,
# Tables VIII and IX of the supplementary material (also in the authors'
# FrankaEmikaPandaDynModel repository): masses, COMs in the modified-DH link frames,
# and inertia tensors about the COM with axes parallel to the link frame.  Values
# are used unchanged: all seven tensors are positive definite and satisfy the
# triangle inequality (link 2 only just: lambda1 + lambda2 - lambda3 = 1.7e-6 kg m^2).
# Link 7 is the bare link without the hand.
#
# Viscous friction: the paper's friction model is
#   tau_f = phi1/(1 + exp(-phi2 (qd + phi3))) - phi1/(1 + exp(-phi2 phi3)),
#   phi1 = [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489],
#   phi2 = [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336],
#   phi3 = [0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526].
# It is Coulomb-like (saturating sigmoid); `viscous` is its linearisation at rest,
#   F_v = phi1 phi2 s (1 - s),  s = 1/(1 + exp(-phi2 phi3)),
# = [0.692, 1.950, 1.538, 1.770, 1.730, 1.257, 1.459] N m s/rad.  This is only valid
# for small speeds (|qd| below about 0.1 rad/s); the secant slope at 0.5 rad/s is
# roughly half of it.
#
# Subtasks: the joint angles q3, q5, q6, q7.  Then Jbar is regular iff the 3x3
# position Jacobian in (q1, q2, q4) is, i.e. away from the shoulder (flange over
# axis 1) and elbow singularities.  Working range used for checks: Franka's joint
# limits q1, q3, q5, q7 in [-2.8973, 2.8973], q2 [-1.7628, 1.7628],
# q4 [-3.0718, -0.0698], q6 [-0.0175, 3.7525] rad.
name: panda
description: >-
  Franka Emika Panda (7R, modified DH) with the identified inertial data of Gaz et al.
  (RA-L 2019) and their friction model linearised at rest; position task, joint-angle
  subtasks q3, q5, q6, q7.
convention: modified
gravity: [0, 0, -9.81]
joints:
  - {type: revolute, a: 0,       alpha: 0,       d: 0.333, theta: 0}
  - {type: revolute, a: 0,       alpha: "-pi/2", d: 0,     theta: 0}
  - {type: revolute, a: 0,       alpha: "pi/2",  d: 0.316, theta: 0}
  - {type: revolute, a: 0.0825,  alpha: "pi/2",  d: 0,     theta: 0}
  - {type: revolute, a: -0.0825, alpha: "-pi/2", d: 0.384, theta: 0}
  - {type: revolute, a: 0,       alpha: "pi/2",  d: 0,     theta: 0}
  - {type: revolute, a: 0.088,   alpha: "pi/2",  d: 0,     theta: 0}
links:
  - mass: 4.970684
    com: [3.875e-03, 2.081e-03, 0]
    inertia: {xx: 7.0337e-01, yy: 7.0661e-01, zz: 9.1170e-03, xy: -1.3900e-04, xz: 6.7720e-03, yz: 1.9169e-02}
    viscous: 0.692
  - mass: 0.646926
    com: [-3.141e-03, -2.872e-02, 3.495e-03]
    inertia: {xx: 7.9620e-03, yy: 2.8110e-02, zz: 2.5995e-02, xy: -3.9250e-03, xz: 1.0254e-02, yz: 7.0400e-04}
    viscous: 1.950
  - mass: 3.228604
    com: [2.7518e-02, 3.9252e-02, -6.6502e-02]
    inertia: {xx: 3.7242e-02, yy: 3.6155e-02, zz: 1.0830e-02, xy: -4.7610e-03, xz: -1.1396e-02, yz: -1.2805e-02}
    viscous: 1.538
  - mass: 3.587895
    com: [-5.317e-02, 1.04419e-01, 2.7454e-02]
    inertia: {xx: 2.5853e-02, yy: 1.9552e-02, zz: 2.8323e-02, xy: 7.7960e-03, xz: -1.3320e-03, yz: 8.6410e-03}
    viscous: 1.770
  - mass: 1.225946
    com: [-1.1953e-02, 4.1065e-02, -3.8437e-02]
    inertia: {xx: 3.5549e-02, yy: 2.9474e-02, zz: 8.6270e-03, xy: -2.1170e-03, xz: -4.0370e-03, yz: 2.2900e-04}
    viscous: 1.730
  - mass: 1.666555
    com: [6.0149e-02, -1.4117e-02, -1.0517e-02]
    inertia: {xx: 1.9640e-03, yy: 4.3540e-03, zz: 5.4330e-03, xy: 1.0900e-04, xz: -1.1580e-03, yz: 3.4100e-04}
    viscous: 1.257
  - mass: 0.735522
    com: [1.0517e-02, -4.252e-03, 6.1597e-02]
    inertia: {xx: 1.2516e-02, yy: 1.0027e-02, zz: 4.8150e-03, xy: -4.2800e-04, xz: -1.1960e-03, yz: -7.4100e-04}
    viscous: 1.459
tool: [0, 0, 0.107]
task: [ee_x, ee_y, ee_z]
subtasks:
  - name: upper_arm_roll
    expr: q3
  - name: forearm_roll
    expr: q5
  - name: wrist_pitch
    expr: q6
  - name: flange_roll
    expr: q7
# Gains: proposed by `symgen tune robots/panda.yaml` (docs/gains.md): a 1 Hz task bandwidth at the
# default 1 kHz, each gain holding up to >= 4x its value over check's configuration sample.
controller:
  alpha: 6.283185307179586
  Kr: [13.105201921264205, 17.002224793386958, 5.210254773612992, 17.646294078057558, 0.7576999114303117, 0.9942999357825938, 0.1689898735940998]
  Gamma: 0.005361436148743089
# A 2 cm step of ee_x from rest at q0 (the best-conditioned pose of check's sample; the other
# rows held at their value there), 3 s: converges with the gains above (docs/gains.md).
simulation:
  q0: [2.7086, 1.9009, -0.7298, 1.7662, 0.2878, -0.5673, -0.274]
  duration: 3
  task: [-0.22786619085269008, 0.0031646334217983046, 0.3674318121327949]
  subtasks: [-0.7298, 0.2878, -0.5673, -0.274]
