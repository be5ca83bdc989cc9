# UR5 (example-robot-data 6.0.0, ur_description/urdf/ur5_robot.urdf): see README.md here.
name: ur5
kind: articulated
axis_num: 6
manufacturer: Universal Robots (example-robot-data description)
type: UR5
urdf: ../../../.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
frames: {base_link: base_link, flange_link: tool0}
cmd_cycle_ms: 8
queue_depth: 16
joints:
  - {name: shoulder_pan_joint, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 150}
  - {name: shoulder_lift_joint, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 150}
  - {name: elbow_joint, kind: revolute, unit: deg, soft_limits: [-180, 180], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 150}
  - {name: wrist_1_joint, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 183, min_accel_time: 0.2, max_jerk: 18300, max_effort: 28}
  - {name: wrist_2_joint, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 183, min_accel_time: 0.2, max_jerk: 18300, max_effort: 28}
  - {name: wrist_3_joint, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 183, min_accel_time: 0.2, max_jerk: 18300, max_effort: 28}
home: [0, -90, 90, -90, -90, 0]
cartesian:
  max_speed: {translation_mm_s: 1000, rotation_deg_s: 180}
  min_accel_time: 0.2
  max_jerk: {translation_mm_s3: 100000, rotation_deg_s3: 18000}
  soft_limits: {x: [-1100, 1100], y: [-1100, 1100], z: [-1000, 1200]}
