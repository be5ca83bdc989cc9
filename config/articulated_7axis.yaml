# articulated_7axis: 7-axis S-R-S arm, dimensions, ranges, speeds and torques of the KUKA LBR iiwa 14 R820
#   (d_bs 360, d_se 420, d_ew 400, d_wf 126 mm); J4 turns about -y as on the real arm.
# Units: joint values in the joint's ACT unit (deg or mm), speeds per second, times in s,
# efforts in N m (revolute) or N (prismatic); Cartesian values in mm and deg.
# Soft limits below are the catalogue ranges; the URDF (hard) limits are 2 deg / 2 mm wider.
name: articulated_7axis
kind: articulated
axis_num: 7
manufacturer: act_interface project (simulated)
type: 7-axis arm (KUKA LBR iiwa 14 R820 class)
urdf: urdf/articulated_7axis.urdf
frames:
  base_link: base_link
  flange_link: flange_plate
  shoulder_link: link2
  elbow_link: link4
  wrist_link: link6
cmd_cycle_ms: 4
queue_depth: 16
joints:   # ACT order J1..Jn (URDF joint names)
  - {name: J1, kind: revolute, unit: deg, soft_limits: [-170, 170], max_speed: 85, min_accel_time: 0.3, max_jerk: 3800, max_effort: 320}
  - {name: J2, kind: revolute, unit: deg, soft_limits: [-120, 120], max_speed: 85, min_accel_time: 0.3, max_jerk: 3800, max_effort: 320}
  - {name: J3, kind: revolute, unit: deg, soft_limits: [-170, 170], max_speed: 100, min_accel_time: 0.3, max_jerk: 4400, max_effort: 176}
  - {name: J4, kind: revolute, unit: deg, soft_limits: [-120, 120], max_speed: 75, min_accel_time: 0.3, max_jerk: 3300, max_effort: 176}
  - {name: J5, kind: revolute, unit: deg, soft_limits: [-170, 170], max_speed: 130, min_accel_time: 0.3, max_jerk: 5800, max_effort: 110}
  - {name: J6, kind: revolute, unit: deg, soft_limits: [-120, 120], max_speed: 135, min_accel_time: 0.3, max_jerk: 6000, max_effort: 40}
  - {name: J7, kind: revolute, unit: deg, soft_limits: [-175, 175], max_speed: 135, min_accel_time: 0.3, max_jerk: 6000, max_effort: 40}
home: [0, 30, 0, -90, 0, 60, 0]
cartesian:
  max_speed: {translation_mm_s: 1000, rotation_deg_s: 180}
  min_accel_time: 0.3
  max_jerk: {translation_mm_s3: 44000, rotation_deg_s3: 8000}
  soft_limits: {x: [-1100, 1100], y: [-1100, 1100], z: [0, 1460]}   # control point in the robot frame; reach of the flange grown by 150 mm, z not below the floor
gripper:
  joints: [gripper_finger_joint, gripper_finger_mirror_joint]   # [axis, mirror]
  closed_mm: 0.0        # finger joint position at 0 % (jaws 2 mm apart)
  open_mm: 20.0         # at 100 % (jaws 42 mm apart)
  max_speed_mm_s: 50.0
  max_force_n: 40.0     # class of the Schunk EGP 40 / Robotiq Hand-E
