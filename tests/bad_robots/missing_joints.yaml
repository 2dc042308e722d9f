# expect: joints: missing required key
name: bad
convention: standard
gravity: [0, 0, 0]
constants: {l1: 0.3, l2: 0.2}
links: []
task: [ee_x]
