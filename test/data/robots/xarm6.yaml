# UFACTORY xArm6 (pybullet_data xarm/xarm6_robot.urdf; its rpy are rounded: 1.5708): README.md here.
name: xarm6
kind: articulated
axis_num: 6
manufacturer: UFACTORY (pybullet_data description)
type: xArm6
urdf: ../../../.venv/lib/python3.11/site-packages/pybullet_data/xarm/xarm6_robot.urdf
frames: {base_link: link_base, flange_link: link6}
cmd_cycle_ms: 4
queue_depth: 16
joints:
  - {name: joint1, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 50}
  - {name: joint2, kind: revolute, unit: deg, soft_limits: [-117.97, 120], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 50}
  - {name: joint3, kind: revolute, unit: deg, soft_limits: [-225, 10.99], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 32}
  - {name: joint4, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 32}
  - {name: joint5, kind: revolute, unit: deg, soft_limits: [-97, 180], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 32}
  - {name: joint6, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 180, min_accel_time: 0.2, max_jerk: 18000, max_effort: 20}
home: [0, 0, -90, 0, 90, 0]
cartesian:
  max_speed: {translation_mm_s: 1000, rotation_deg_s: 180}
  min_accel_time: 0.2
  max_jerk: {translation_mm_s3: 100000, rotation_deg_s3: 18000}
  soft_limits: {x: [-1000, 1000], y: [-1000, 1000], z: [-700, 1400]}
