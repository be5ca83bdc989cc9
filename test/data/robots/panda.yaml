# Franka Emika Panda (example-robot-data 6.0.0, panda_description/urdf/panda.urdf): README.md here.
name: panda
kind: articulated
axis_num: 7
manufacturer: Franka Emika (example-robot-data description)
type: Panda
urdf: ../../../.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf
frames: {base_link: panda_link0, flange_link: panda_link8, shoulder_link: panda_link2, elbow_link: panda_link4, wrist_link: panda_link6}
cmd_cycle_ms: 4
queue_depth: 16
joints:
  - {name: panda_joint1, kind: revolute, unit: deg, soft_limits: [-166, 166], max_speed: 124.6, min_accel_time: 0.2, max_jerk: 12460, max_effort: 87}
  - {name: panda_joint2, kind: revolute, unit: deg, soft_limits: [-101, 101], max_speed: 124.6, min_accel_time: 0.2, max_jerk: 12460, max_effort: 87}
  - {name: panda_joint3, kind: revolute, unit: deg, soft_limits: [-166, 166], max_speed: 124.6, min_accel_time: 0.2, max_jerk: 12460, max_effort: 87}
  - {name: panda_joint4, kind: revolute, unit: deg, soft_limits: [-176, -4], max_speed: 124.6, min_accel_time: 0.2, max_jerk: 12460, max_effort: 87}
  - {name: panda_joint5, kind: revolute, unit: deg, soft_limits: [-166, 166], max_speed: 149.5, min_accel_time: 0.2, max_jerk: 14950, max_effort: 12}
  - {name: panda_joint6, kind: revolute, unit: deg, soft_limits: [-1, 215], max_speed: 149.5, min_accel_time: 0.2, max_jerk: 14950, max_effort: 12}
  - {name: panda_joint7, kind: revolute, unit: deg, soft_limits: [-166, 166], max_speed: 149.5, min_accel_time: 0.2, max_jerk: 14950, max_effort: 12}
home: [0, -45, 0, -135, 0, 90, 45]
cartesian:
  max_speed: {translation_mm_s: 1000, rotation_deg_s: 180}
  min_accel_time: 0.2
  max_jerk: {translation_mm_s3: 100000, rotation_deg_s3: 18000}
  soft_limits: {x: [-1100, 1100], y: [-1100, 1100], z: [-800, 1350]}
