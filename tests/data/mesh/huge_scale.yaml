# scenarios/mega6/shelf.yaml with its shelf mesh scaled by 1e300 (tests: mesh scales are bounded).
name: mega6_shelf
robot: {file: mega6}
tool:
  gripper: {open_width: 0.045, finger: [0.006, 0.012, 0.035], palm: [0.02, 0.06, 0.008]}
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
  - {id: shelf, mesh: ../../../meshes/scenario/shelf.stl, scale: [1e300, 1, 1], xyz: [0.18, -0.15, 0.0]}
objects:
  - {id: part_a, box: [0.025, 0.025, 0.03], mass: 0.02, xyz: [0.22, 0.10, 0.015]}
  - {id: part_b, cylinder: [0.012, 0.03], mass: 0.015, xyz: [0.27, 0.05, 0.015]}
tasks:
  - {pick: part_a, place: {xyz: [0.18, -0.18, 0.0765]}}
  - {pick: part_b, place: {xyz: [0.18, -0.11, 0.0765]}}
grasp: {strategy: top_down, approach: 0.03, lift: 0.07, retreat: 0.03}
seed: 4
