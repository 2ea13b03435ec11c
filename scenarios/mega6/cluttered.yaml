# A cluttered table: posts, a ball and a low wall between the parts and their places.
name: mega6_cluttered
robot: {file: mega6}
tool:
  gripper: {open_width: 0.045, finger: [0.006, 0.012, 0.035], palm: [0.02, 0.06, 0.008]}
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
  - {id: wall, box: [0.12, 0.01, 0.06], xyz: [0.24, 0.0, 0.03]}
  - {id: post_1, cylinder: [0.012, 0.14], xyz: [0.16, 0.09, 0.07]}
  - {id: post_2, cylinder: [0.012, 0.14], xyz: [0.33, -0.08, 0.07]}
  - {id: ball, sphere: 0.025, xyz: [0.20, -0.14, 0.025]}
objects:
  - {id: cube, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.26, 0.10, 0.0125]}
  - {id: can, cylinder: [0.013, 0.035], mass: 0.02, xyz: [0.18, 0.16, 0.0175]}
tasks:
  - {pick: cube, place: {xyz: [0.26, -0.10, 0.0125]}}
  - {pick: can, place: {xyz: [0.15, -0.21, 0.0175]}}
grasp: {strategy: top_down, approach: 0.05, lift: 0.07, retreat: 0.05}
seed: 5
