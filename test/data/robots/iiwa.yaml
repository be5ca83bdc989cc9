# KUKA LBR iiwa (pybullet_data kuka_iiwa/model.urdf): see README.md here.
name: iiwa
kind: articulated
axis_num: 7
manufacturer: KUKA (pybullet_data description)
type: LBR iiwa
urdf: ../../../.venv/lib/python3.11/site-packages/pybullet_data/kuka_iiwa/model.urdf
frames: {base_link: lbr_iiwa_link_0, flange_link: lbr_iiwa_link_7, shoulder_link: lbr_iiwa_link_2, elbow_link: lbr_iiwa_link_4, wrist_link: lbr_iiwa_link_6}
cmd_cycle_ms: 4
queue_depth: 16
joints:
  - {name: lbr_iiwa_joint_1, kind: revolute, unit: deg, soft_limits: [-170, 170], max_speed: 85, min_accel_time: 0.3, max_jerk: 3800, max_effort: 300}
  - {name: lbr_iiwa_joint_2, kind: revolute, unit: deg, soft_limits: [-119.99, 119.99], max_speed: 85, min_accel_time: 0.3, max_jerk: 3800, max_effort: 300}
  - {name: lbr_iiwa_joint_3, kind: revolute, unit: deg, soft_limits: [-170, 170], max_speed: 100, min_accel_time: 0.3, max_jerk: 4400, max_effort: 300}
  - {name: lbr_iiwa_joint_4, kind: revolute, unit: deg, soft_limits: [-119.99, 119.99], max_speed: 75, min_accel_time: 0.3, max_jerk: 3300, max_effort: 300}
  - {name: lbr_iiwa_joint_5, kind: revolute, unit: deg, soft_limits: [-170, 170], max_speed: 130, min_accel_time: 0.3, max_jerk: 5800, max_effort: 300}
  - {name: lbr_iiwa_joint_6, kind: revolute, unit: deg, soft_limits: [-119.99, 119.99], max_speed: 135, min_accel_time: 0.3, max_jerk: 6000, max_effort: 300}
  - {name: lbr_iiwa_joint_7, kind: revolute, unit: deg, soft_limits: [-175, 175], max_speed: 135, min_accel_time: 0.3, max_jerk: 6000, max_effort: 300}
home: [0, 30, 0, -90, 0, 60, 0]
cartesian:
  max_speed: {translation_mm_s: 1000, rotation_deg_s: 180}
  min_accel_time: 0.3
  max_jerk: {translation_mm_s3: 44000, rotation_deg_s3: 8000}
  soft_limits: {x: [-1250, 1250], y: [-1250, 1250], z: [-1000, 1560]}
