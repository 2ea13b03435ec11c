# A list where a joint name belongs.
joint_limits:
  [j1]: {has_acceleration_limits: true, max_acceleration: 5}
