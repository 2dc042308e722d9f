# expect: links[0].inertia: inertia about the COM must be positive semidefinite
name: bad
convention: standard
gravity: [0, 0, 0]
constants: {l1: 0.3, l2: 0.2}
joints:
  - {type: revolute, a: l1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: l2, alpha: 0, d: 0, theta: 0}
links:
  - {mass: 1.0, com: [-0.15, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0.01, xz: 0, yz: 0}}
  - {mass: 0.5, com: [-0.1, 0, 0], inertia: {xx: 0.001, yy: 0.002, zz: 0.002, xy: 0, xz: 0, yz: 0}}
task: [ee_x]
subtasks:
  - {name: elbow, expr: "q2"}
