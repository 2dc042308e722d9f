# expect: joints: 21 joints: symgen supports at most 20
name: bad
convention: standard
gravity: [0, 0, 0]
joints:
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}
links:
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
task: [ee_x, ee_y]
