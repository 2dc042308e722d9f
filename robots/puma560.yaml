# puma560 -- Unimation PUMA 560, standard DH, with the widely used dynamic data of
# P. Corke, Robotics Toolbox, mdl_puma560 / Puma560() (roboticstoolbox-python,
# models/DH/Puma560.py), which come from Armstrong, Khatib, Burdick, "The Explicit
# Dynamic Model and Inertial Parameters of the Puma 560 Arm", ICRA 1986, and Corke &
# Armstrong-Helouvry, "A search for consensus among model parameters reported for the
# PUMA 560 robot", ICRA 1994.  SI units throughout.
#
# Kinematics: Corke's standard DH table, a = [0, 0.4318, 0.0203, 0, 0, 0],
# d = [0, 0, 0.15005, 0.4318, 0, 0], alpha = [pi/2, 0, -pi/2, pi/2, -pi/2, 0], no
# joint offsets.  The base frame is at the shoulder (d1 = 0 as in mdl_puma560; newer
# roboticstoolbox-python versions use d1 = 0.672 m, the mounting-surface height, which
# changes neither M nor G).  Frame 6 is the wrist centre (d6 = 0); the task point is
# a tool point 0.1 m out along z6 (tool: [0, 0, 0.1], an assumed gripper length), so
# that the position depends on q4 and q5 (it never depends on q6, the tool point
# lies on axis 6).
#
# Inertial data (Corke, in link frame i, inertia about the COM, diagonal):
#   m = [0, 17.4, 4.8, 0.82, 0.34, 0.09] kg
#   r = [0 0 0], [-0.3638 0.006 0.2275], [-0.0203 -0.0141 0.070], [0 0.019 0], [0 0 0],
#       [0 0 0.032] m
#   I (xx yy zz) = [0 0.35 0], [0.13 0.524 0.539], [0.066 0.086 0.0125],
#       [1.8e-3 1.3e-3 1.8e-3], [0.3e-3 0.4e-3 0.3e-3], [0.15e-3 0.15e-3 0.04e-3] kg m^2
# Deviations forced by symgen's checks (mass > 0, inertia positive definite and
# satisfying the triangle inequality), documented here:
#   * Link 1: Corke's m1 = 0 (Armstrong found no value; it does not enter the
#     dynamics because the COM lies on joint axis 1).  Here m1 = 13 kg, an ASSUMED
#     plausible mass for the rotating trunk; with com = [0, 0, 0] (on axis 1) it has
#     no effect on M, Vm or G.  Corke's I1 = diag(0, 0.35, 0) has only the moment
#     about axis 1 (y1 = z0); the other two moments, which never enter the dynamics
#     (link 1 only spins about y1), are set to 0.35 each -- roughly a cylinder of
#     radius 0.23 m and height 0.4 m for 13 kg -- so the tensor is positive definite
#     and satisfies the triangle inequality.  Iyy1 = 0.35 is kept.
#   * Link 3: Corke's diag(0.066, 0.086, 0.0125) violates the triangle inequality
#     (0.066 + 0.0125 < 0.086).  Minimal fix: the deficit 0.0075 is split equally
#     over the three moments with a small margin (+0.0026, -0.0026, +0.0026):
#     diag(0.0686, 0.0834, 0.0151).
# Motor (armature) inertia is ignored: Corke's Jm*G^2 (0.784, 2.325, 0.577, 0.191,
# 0.171, 0.194 kg m^2) is a rotor term that symgen's rigid-link model cannot
# represent (it would need rotor bodies); add it to M's diagonal by hand if needed.
# Viscous friction (link side): Corke's motor-side B times G^2, with
#   B = [1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6] N m s/rad and
#   G = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]:
#   B G^2 = [5.8018, 9.4969, 3.9804, 0.4116, 0.4273, 0.2158] N m s/rad.
# Corke's Coulomb friction Tc is not modelled.
#
# Subtasks: the three wrist joint angles q4, q5, q6.  Then det(Jbar) equals the
# determinant of the 3x3 position Jacobian in q1, q2, q3 (at fixed wrist), so Jbar is
# singular only at the arm's own shoulder (tool point on axis 1) and elbow
# (stretched forearm) singularities.  Working range used for checks: Corke's qlim,
# q1 in [-160, 160] deg, q2 [-45, 225], q3 [-225, 45], q4 [-110, 170], q5 [-100, 100],
# q6 [-266, 266].
name: puma560
description: >-
  Unimation PUMA 560, standard DH, dynamic data from Corke's Robotics Toolbox
  (mdl_puma560; Armstrong et al. 1986, Corke and Armstrong-Helouvry 1994), link-side
  viscous friction B*G^2, motor inertia ignored; position task, wrist-angle subtasks.
convention: standard
gravity: [0, 0, -9.81]
joints:
  - {type: revolute, a: 0,      alpha: "pi/2",  d: 0,       theta: 0}
  - {type: revolute, a: 0.4318, alpha: 0,       d: 0,       theta: 0}
  - {type: revolute, a: 0.0203, alpha: "-pi/2", d: 0.15005, theta: 0}
  - {type: revolute, a: 0,      alpha: "pi/2",  d: 0.4318,  theta: 0}
  - {type: revolute, a: 0,      alpha: "-pi/2", d: 0,       theta: 0}
  - {type: revolute, a: 0,      alpha: 0,       d: 0,       theta: 0}
links:
  - mass: 13.0          # assumed (Corke: 0); no effect, COM on axis 1
    com: [0, 0, 0]
    inertia: {xx: 0.35, yy: 0.35, zz: 0.35, xy: 0, xz: 0, yz: 0}   # Corke: diag(0, 0.35, 0)
    viscous: 5.8018
  - mass: 17.4
    com: [-0.3638, 0.006, 0.2275]
    inertia: {xx: 0.13, yy: 0.524, zz: 0.539, xy: 0, xz: 0, yz: 0}
    viscous: 9.4969
  - mass: 4.8
    com: [-0.0203, -0.0141, 0.070]
    inertia: {xx: 0.0686, yy: 0.0834, zz: 0.0151, xy: 0, xz: 0, yz: 0}   # Corke: diag(0.066, 0.086, 0.0125)
    viscous: 3.9804
  - mass: 0.82
    com: [0, 0.019, 0]
    inertia: {xx: 1.8e-3, yy: 1.3e-3, zz: 1.8e-3, xy: 0, xz: 0, yz: 0}
    viscous: 0.4116
  - mass: 0.34
    com: [0, 0, 0]
    inertia: {xx: 0.3e-3, yy: 0.4e-3, zz: 0.3e-3, xy: 0, xz: 0, yz: 0}
    viscous: 0.4273
  - mass: 0.09
    com: [0, 0, 0.032]
    inertia: {xx: 0.15e-3, yy: 0.15e-3, zz: 0.04e-3, xy: 0, xz: 0, yz: 0}
    viscous: 0.2158
tool: [0, 0, 0.1]
task: [ee_x, ee_y, ee_z]
subtasks:
  - name: wrist_roll
    expr: q4
  - name: wrist_pitch
    expr: q5
  - name: flange_roll
    expr: q6
# Gains: proposed by `symgen tune robots/puma560.yaml` (docs/gains.md): a 1 Hz task bandwidth at the
# default 1 kHz, each gain holding up to >= 4x its value over check's configuration sample.
controller:
  alpha: 6.283185307179586
  Kr: [156.42558354051707, 133.47147198447215, 35.41067993277888, 0.16400000058943637, 0.06421600000000001, 0.004000000000000001]
  Gamma: 0.00010599594174268105
# A 2 cm step of ee_x from rest at q0 (the best-conditioned pose of check's sample; the other
# rows held at their value there), 3 s: converges with the gains above (docs/gains.md).
simulation:
  q0: [-1.9439, 2.2805, 0.4047, -0.0974, 2.5059, -2.6012]
  duration: 3
  task: [0.031956099249416156, 0.4263554542869292, -0.004926379270470148]
  subtasks: [-0.0974, 2.5059, -2.6012]
