# A goal beyond base_yqw's limit of pi/2 (tests).
group_name: arm
start_state:
  joint_state:
?   name: [base_yaw, shoulder, elbow, wrist_roll, wrist_pitch, tool_roll]
    position: [0, 0, 0, 0, 0, 0]
goal_constraints:
  - joint_constraints:
      - {joint_name: base_yaw, position: 3.0}
      - {joint_name: shoulder, position: 0.2}
      - {joint_name: elbow, position: 0.3}
      - {joint_name: wrist_roll, position: 0}
      - {joint_name: wrist_pitch, position: 0.1}
      - {joint_name: tool_roll, position: 0}
