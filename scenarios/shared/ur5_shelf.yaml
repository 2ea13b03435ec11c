# UR5 (from the shared robots, referenced through ${ARMKIT_SHARED_DIR}) taking two boxes off a
# shelf from the side and dropping them top-down onto the table. The boxes stand square to the
# shelf, 10.3° and 9.8° off the direction from the robot's base: the fingers close across their
# faces (gap = box width), not on their corners.
name: ur5_shelf
robot: {file: "${ARMKIT_SHARED_DIR}/robots/ur5/ur5.urdf", tip: tool0}
tool:
  tcp: {xyz: [0, 0, 0.09]}
  gripper:
    open_width: 0.07
    finger: [0.01, 0.02, 0.06]
    palm: [0.03, 0.11, 0.02]
    body: {box: [0.06, 0.06, 0.01], xyz: [0, 0, 0.005]}  # between tool0 and the palm
scene:
  - {id: table, box: [1.6, 1.6, 0.04], xyz: [0.3, 0, -0.022]}
  - {id: board, box: [0.3, 0.6, 0.02], xyz: [0.6, 0, 0.29]}
  - {id: top_board, box: [0.3, 0.6, 0.02], xyz: [0.6, 0, 0.58]}
  - {id: back, box: [0.02, 0.6, 0.3], xyz: [0.76, 0, 0.435]}
objects:
  - {id: box_a, box: [0.05, 0.05, 0.08], mass: 0.3, xyz: [0.55, 0.1, 0.341]}
  - {id: box_b, box: [0.05, 0.05, 0.08], mass: 0.3, xyz: [0.58, -0.1, 0.341]}
tasks:
  - {pick: box_a, grasp: {pick: side, place: top_down}, place: {xyz: [0.15, -0.5, 0.026]}}
  - {pick: box_b, grasp: {pick: side, place: top_down}, place: {xyz: [-0.05, -0.5, 0.026]}}
grasp: {approach: 0.08, lift: 0.05, retreat: 0.08}
start: [-1.57, -1.57, 1.57, -1.57, -1.57, 0]
limits: {velocity_scaling: 0.5, acceleration_scaling: 0.5}
seed: 5
