# scara -- a generic 4-DOF SCARA arm (RRPR), standard DH.  Not a specific product:
# dimensions and masses are ASSUMED, chosen to be typical of a mid-size SCARA with a
# 0.4 m inner arm and a 0.3 m outer arm (0.7 m reach).
#
# Kinematics (standard DH, cf. the SCARA example in Spong, Hutchinson, Vidyasagar,
# "Robot Modeling and Control"):
#   joint 1  revolute   a = l1 = 0.4, alpha = 0,  d = h = 0.4 (height of the arm plane)
#   joint 2  revolute   a = l2 = 0.3, alpha = pi  (z2 points down, along the quill)
#   joint 3  prismatic  a = 0, alpha = 0, d = q3 (quill stroke, downwards, 0..0.2 m)
#   joint 4  revolute   a = 0, alpha = 0, d = d4 = 0.1 (flange below the quill end)
# The task point is the frame-4 origin on the quill axis (no tool offset), so the
# position does not depend on q4; the subtask is the tool yaw about the vertical,
# q1 + q2 - q4 (joint 4 turns about z3, which points down).  det(Jbar) = l1 l2 sin(q2)
# up to sign: Jbar is singular only with the elbow stretched or folded (q2 = 0, pi).
#
# Inertial data (ASSUMED), in link frame i, inertia about the COM:
#   link 1  inner arm, aluminium casting modelled as a box 0.5 x 0.12 x 0.08 m,
#           m = 5.0 kg, COM mid-way between the axes (x = -l1/2 in frame 1);
#           xx = m(w^2 + t^2)/12, yy = m(L^2 + t^2)/12, zz = m(L^2 + w^2)/12.
#   link 2  outer arm incl. the quill drive, box 0.4 x 0.1 x 0.08 m, m = 4.0 kg,
#           COM mid-way (x = -l2/2 in frame 2); same box formulas.
#   link 3  quill (ball-screw spline), steel rod 0.3 m long, radius 0.01 m,
#           m = 0.8 kg; its lower end is the frame-3 origin and it extends upwards,
#           i.e. COM at z3 = -0.15 m; xx = yy = m(L^2/12 + R^2/4), zz = m R^2/2.
#   link 4  flange and a light tool, cylinder 0.1 m long, radius 0.03 m, m = 0.5 kg,
#           between the frame-3 and frame-4 origins (COM at z4 = -0.05 m).
# Viscous friction (ASSUMED order-of-magnitude, link side): 1.0 and 0.5 N m s/rad on
# joints 1 and 2, 20 N s/m on the quill, 0.05 N m s/rad on joint 4.
# Working range used for checks: q1 in [-130, 130] deg, q2 in [-145, 145] deg,
# q3 in [0, 0.2] m, q4 in [-pi, pi].
name: scara
description: >-
  Generic 4-DOF RRPR SCARA (0.4 m + 0.3 m arms, 0.2 m quill stroke), assumed masses
  and inertias, viscous friction; position task, tool-yaw subtask.
convention: standard
gravity: [0, 0, -9.81]
constants:
  l1: 0.4
  l2: 0.3
  h: 0.4
  d4: 0.1
joints:
  - {type: revolute,  a: l1, alpha: 0,    d: h,  theta: 0}
  - {type: revolute,  a: l2, alpha: "pi", d: 0,  theta: 0}
  - {type: prismatic, a: 0,  alpha: 0,    d: 0,  theta: 0}
  - {type: revolute,  a: 0,  alpha: 0,    d: d4, theta: 0}
links:
  - mass: 5.0
    com: ["-l1/2", 0, 0]
    inertia: {xx: "5.0*(0.12**2 + 0.08**2)/12", yy: "5.0*(0.5**2 + 0.08**2)/12", zz: "5.0*(0.5**2 + 0.12**2)/12", xy: 0, xz: 0, yz: 0}
    viscous: 1.0
  - mass: 4.0
    com: ["-l2/2", 0, 0]
    inertia: {xx: "4.0*(0.1**2 + 0.08**2)/12", yy: "4.0*(0.4**2 + 0.08**2)/12", zz: "4.0*(0.4**2 + 0.1**2)/12", xy: 0, xz: 0, yz: 0}
    viscous: 0.5
  - mass: 0.8
    com: [0, 0, -0.15]
    inertia: {xx: "0.8*(0.3**2/12 + 0.01**2/4)", yy: "0.8*(0.3**2/12 + 0.01**2/4)", zz: "0.8*0.01**2/2", xy: 0, xz: 0, yz: 0}
    viscous: 20.0
  - mass: 0.5
    com: [0, 0, "-d4/2"]
    inertia: {xx: "0.5*(0.1**2/12 + 0.03**2/4)", yy: "0.5*(0.1**2/12 + 0.03**2/4)", zz: "0.5*0.03**2/2", xy: 0, xz: 0, yz: 0}
    viscous: 0.05
task: [ee_x, ee_y, ee_z]
subtasks:
  - name: tool_yaw
    expr: "q1 + q2 - q4"
# Gains: proposed by `symgen tune robots/scara.yaml` (docs/gains.md): a 1 Hz task bandwidth at the
# default 1 kHz, each gain holding up to >= 4x its value over check's configuration sample.
controller:
  alpha: 6.283185307179586
  Kr: [63.009910172934795, 26.39316666666665, 130.0, 0.022500000000000003]
  Gamma: 0.007058906425725805
# A 2 cm step of ee_x from rest at q0 (the best-conditioned pose of check's sample; the other
# rows held at their value there), 3 s: converges with the gains above (docs/gains.md).
simulation:
  q0: [0.2943, -0.817, -0.3869, -3.0368]
  duration: 3
  task: [0.6627445028341353, -0.03373842371751337, 0.6869000000000001]
  subtasks: [2.5141]
