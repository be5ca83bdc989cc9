# articulated_6axis: 6-axis articulated arm with a spherical wrist, dimensions, ranges and speeds of the
#   ABB IRB 120 (d1 290, a2 270, a3 70, d4 302, d6 72 mm); flange frame as ABB tool0.
# Units: joint values in the joint's ACT unit (deg or mm), speeds per second, times in s,
# efforts in N m (revolute) or N (prismatic); Cartesian values in mm and deg.
# Soft limits below are the catalogue ranges; the URDF (hard) limits are 2 deg / 2 mm wider.
name: articulated_6axis
kind: articulated
axis_num: 6
manufacturer: act_interface project (simulated)
type: 6-axis arm (ABB IRB 120 class)
urdf: urdf/articulated_6axis.urdf
frames:
  base_link: base_link
  flange_link: flange_plate
  shoulder_link: link2
  elbow_link: link3
  wrist_link: link5
cmd_cycle_ms: 4
queue_depth: 16
joints:   # ACT order J1..Jn (URDF joint names)
  - {name: J1, kind: revolute, unit: deg, soft_limits: [-165, 165], max_speed: 250, min_accel_time: 0.15, max_jerk: 44000, max_effort: 80}
  - {name: J2, kind: revolute, unit: deg, soft_limits: [-110, 110], max_speed: 250, min_accel_time: 0.15, max_jerk: 44000, max_effort: 80}
  - {name: J3, kind: revolute, unit: deg, soft_limits: [-110, 70], max_speed: 250, min_accel_time: 0.15, max_jerk: 44000, max_effort: 40}
  - {name: J4, kind: revolute, unit: deg, soft_limits: [-160, 160], max_speed: 320, min_accel_time: 0.15, max_jerk: 57000, max_effort: 15}
  - {name: J5, kind: revolute, unit: deg, soft_limits: [-120, 120], max_speed: 320, min_accel_time: 0.15, max_jerk: 57000, max_effort: 15}
  - {name: J6, kind: revolute, unit: deg, soft_limits: [-400, 400], max_speed: 420, min_accel_time: 0.15, max_jerk: 75000, max_effort: 10}
home: [0, 0, 0, 0, 90, 0]
cartesian:
  max_speed: {translation_mm_s: 1000, rotation_deg_s: 360}
  min_accel_time: 0.2
  max_jerk: {translation_mm_s3: 100000, rotation_deg_s3: 36000}
  soft_limits: {x: [-800, 800], y: [-800, 800], z: [0, 1100]}   # control point in the robot frame; reach of the flange grown by 150 mm, z not below the floor
gripper:
  joints: [gripper_finger_joint, gripper_finger_mirror_joint]   # [axis, mirror]
  closed_mm: 0.0        # finger joint position at 0 % (jaws 2 mm apart)
  open_mm: 20.0         # at 100 % (jaws 42 mm apart)
  max_speed_mm_s: 50.0
  max_force_n: 40.0     # class of the Schunk EGP 40 / Robotiq Hand-E
