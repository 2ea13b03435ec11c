# Light assembly: a three-cube tower built on a base plate.
name: mega6_stacking
robot: {file: mega6}
tool:
  gripper: {open_width: 0.045, finger: [0.006, 0.012, 0.035], palm: [0.02, 0.06, 0.008]}
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
  - {id: plate, box: [0.06, 0.06, 0.004], xyz: [0.25, -0.12, 0.002]}
objects:
  - {id: c1, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.20, 0.10, 0.0125]}
  - {id: c2, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.25, 0.13, 0.0125]}
  - {id: c3, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.30, 0.08, 0.0125]}
tasks:
  - {pick: c1, place: {xyz: [0.25, -0.12, 0.0172], rpy: [0, 0, 0]}}
  - {pick: c2, place: {xyz: [0.25, -0.12, 0.0424], rpy: [0, 0, 0]}}
  - {pick: c3, place: {xyz: [0.25, -0.12, 0.0676], rpy: [0, 0, 0]}}
grasp: {strategy: top_down, approach: 0.04, lift: 0.05, retreat: 0.04}
seed: 3
