# planar4 -- the simulated 4-DOF planar arm of the paper (Sec. 7, Fig. 8).
#
# Kinematics (paper, Eq. 39): four revolute joints about parallel axes, link lengths
# l1 = 0.6 m, l2 = l3 = 0.4 m, l4 = 0.3 m; standard DH with a_i = l_i, alpha_i = 0.
# The paper's arm works in the plane and its model has no gravity term, so gravity is
# zero (equivalently: the plane of motion is horizontal).  Task: end-effector X, Y
# (Eq. 39).  Subtasks: the laser/camera tracer, Eq. 41, and the elbow-angle subtask
# y_s2 = q2 - pi/2, Eq. 42.  Friction is not modelled (the paper's simulation does
# not state any), hence no `viscous` keys.
#
# Inertial data: the paper takes its 4-DOF model from its Refs. [33, 34] without
# printing link data, so the values below are ASSUMED, not published: each link is a
# uniform aluminium-like bar of 5 kg per metre of length (tube plus joint hardware),
# i.e. m = 3.0, 2.0, 2.0, 1.5 kg; COM at mid-link (com = [-l_i/2, 0, 0] in the distal
# DH frame); inertia about the COM of a slender rod of square cross-section
# w = 0.05 m along the x axis:
#   xx = m w^2 / 6,   yy = zz = m (l^2 + w^2) / 12.
# These are positive definite and satisfy the triangle inequality (yy + xx >= zz).
name: planar4
description: >-
  4-DOF planar arm of the paper's simulation (Sec. 7), l = 0.6/0.4/0.4/0.3 m, assumed
  uniform 5 kg/m links; subtasks tracer (Eq. 41) and elbow (Eq. 42); no gravity.
convention: standard
gravity: [0, 0, 0]
constants:
  l1: 0.6
  l2: 0.4
  l3: 0.4
  l4: 0.3
  w: 0.05          # side of the square cross-section used for the rod inertias
joints:
  - {type: revolute, a: l1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: l2, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: l3, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: l4, alpha: 0, d: 0, theta: 0}
links:
  - mass: 3.0
    com: ["-l1/2", 0, 0]
    inertia: {xx: "3.0*w**2/6", yy: "3.0*(l1**2 + w**2)/12", zz: "3.0*(l1**2 + w**2)/12", xy: 0, xz: 0, yz: 0}
  - mass: 2.0
    com: ["-l2/2", 0, 0]
    inertia: {xx: "2.0*w**2/6", yy: "2.0*(l2**2 + w**2)/12", zz: "2.0*(l2**2 + w**2)/12", xy: 0, xz: 0, yz: 0}
  - mass: 2.0
    com: ["-l3/2", 0, 0]
    inertia: {xx: "2.0*w**2/6", yy: "2.0*(l3**2 + w**2)/12", zz: "2.0*(l3**2 + w**2)/12", xy: 0, xz: 0, yz: 0}
  - mass: 1.5
    com: ["-l4/2", 0, 0]
    inertia: {xx: "1.5*w**2/6", yy: "1.5*(l4**2 + w**2)/12", zz: "1.5*(l4**2 + w**2)/12", xy: 0, xz: 0, yz: 0}
task: [ee_x, ee_y]
subtasks:
  - name: tracer
    expr: "l1/2 + l2*cos(q2) + l3*cos(q2 + q3) + l4*cos(q2 + q3 + q4)"
  - name: elbow
    expr: "q2 - pi/2"
# Controller of the paper's simulation (Sec. 7): alpha = K_r = 2 I, Gamma = I, 1 kHz.
controller:
  dt: 0.001
  alpha: 2
  Kr: 2
  Gamma: 1
  # The paper's phi-hat(0) = [0.05, 2, 0.5, 0.2, 2, 1, 0.1] belongs to the 7 constants of
  # its Refs. [33, 34], which are not printed and do not line up with symgen's base set.
  # Choice: the COMs lie on the link axes (MY2 = MY3 = MY4 = 0 known, as for planar3),
  # which leaves 7 estimated parameters, as in the paper, all started from zero (no prior).
  known_parameters: [MY2, MY3, MY4]
  phi0: {ZZ1R: 0, MX2R: 0, ZZ2R: 0, MX3R: 0, ZZ3R: 0, MX4R: 0, ZZ4R: 0}
# Simulation of the paper's Sec. 7: theta(0) = [pi/10, 2 pi/5, pi/10, pi/4], at rest;
# x_d of Eq. (40); y_d1 = y_d2 = 0 (tracer, Eq. 41, and elbow, Eq. 42); 60 s at 1 kHz.
simulation:
  q0: ["pi/10", "2*pi/5", "pi/10", "pi/4"]
  qd0: [0, 0, 0, 0]
  duration: 60
  task:
    - "0.1 + 0.05*cos(0.1*t)*(1 - exp(-0.1*t))"
    - "1.0 + 0.05*sin(0.1*t)*(1 - exp(-0.1*t))"
  subtasks: [0, 0]
  settle_time: 20
