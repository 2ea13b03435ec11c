# Sorting: two cubes into the left bin, the cylinder into the right bin (bins are meshes generated
# by armkit_mega6gen into meshes/scenario/bin.stl; 160 x 120 x 40 mm, origin under the floor's
# centre).
name: mega6_sorting
robot: {file: mega6}
tool:
  gripper: {open_width: 0.045, finger: [0.006, 0.012, 0.05], palm: [0.02, 0.06, 0.008]}
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
  - {id: bin_left, mesh: ../../meshes/scenario/bin.stl, xyz: [0.15, 0.21, 0.0]}
  - {id: bin_right, mesh: ../../meshes/scenario/bin.stl, xyz: [0.15, -0.21, 0.0]}
objects:
  - {id: cube_a, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.24, 0.05, 0.0125]}
  - {id: cube_b, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.29, -0.02, 0.0125], rpy: [0, 0, 0.3]}
  - {id: peg, cylinder: [0.012, 0.04], mass: 0.015, xyz: [0.22, -0.09, 0.02]}
tasks:
  - {pick: cube_a, place: {region: {xyz: [0.15, 0.21, 0.0165], size: [0.06, 0.04, 0]}}}
  - {pick: cube_b, place: {region: {xyz: [0.15, 0.21, 0.0165], size: [0.06, 0.04, 0]}}}
  - {pick: peg, place: {xyz: [0.15, -0.21, 0.024]}}
grasp: {strategy: top_down, approach: 0.06, lift: 0.07, retreat: 0.05}
limits: {velocity_scaling: 0.6, acceleration_scaling: 0.6}
seed: 2
