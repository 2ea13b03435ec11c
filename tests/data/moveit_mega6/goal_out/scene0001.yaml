# A MoveIt planning scene for mega6 (tests): one box out of the arm's reach.
name: far_box
robot_model_name: mega6
robot_state:
  joint_state:
    name: [base_yaw, shoulder, elbow, wrist_roll, wrist_pitch, tool_roll]
    position: [0, 0, 0, 0, 0, 0]
world:
  collision_objects:
    - id: far_box
      primitives:
        - type: box
          dimensions: [0.05, 0.05, 0.05]
      primitive_poses:
        - position: [1.5, 1.5, 0.025]
          orientation: [0, 0, 0, 1]
