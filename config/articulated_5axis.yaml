# articulated_5axis: 5-axis articulated arm, class of the Mitsubishi RV-2AJ (shoulder 300 mm, upper arm
#   250 mm, forearm 160 mm, wrist to flange 72 mm); J2-J4 pitch, J5 rolls about the approach axis.
# Units: joint values in the joint's ACT unit (deg or mm), speeds per second, times in s,
# efforts in N m (revolute) or N (prismatic); Cartesian values in mm and deg.
# Soft limits below are the catalogue ranges; the URDF (hard) limits are 2 deg / 2 mm wider.
name: articulated_5axis
kind: articulated
axis_num: 5
manufacturer: act_interface project (simulated)
type: 5-axis arm (Mitsubishi RV-2AJ class)
urdf: urdf/articulated_5axis.urdf
frames:
  base_link: base_link
  flange_link: flange_plate
  shoulder_link: link2
  elbow_link: link3
  wrist_link: link4
cmd_cycle_ms: 8
queue_depth: 16
joints:   # ACT order J1..Jn (URDF joint names)
  - {name: J1, kind: revolute, unit: deg, soft_limits: [-150, 150], max_speed: 180, min_accel_time: 0.3, max_jerk: 8000, max_effort: 40}
  - {name: J2, kind: revolute, unit: deg, soft_limits: [-60, 120], max_speed: 90, min_accel_time: 0.3, max_jerk: 4000, max_effort: 40}
  - {name: J3, kind: revolute, unit: deg, soft_limits: [-110, 120], max_speed: 135, min_accel_time: 0.3, max_jerk: 6000, max_effort: 20}
  - {name: J4, kind: revolute, unit: deg, soft_limits: [-120, 120], max_speed: 180, min_accel_time: 0.3, max_jerk: 8000, max_effort: 8}
  - {name: J5, kind: revolute, unit: deg, soft_limits: [-200, 200], max_speed: 210, min_accel_time: 0.3, max_jerk: 9300, max_effort: 4}
home: [0, 0, 90, 90, 0]
cartesian:
  max_speed: {translation_mm_s: 500, rotation_deg_s: 180}
  min_accel_time: 0.3
  max_jerk: {translation_mm_s3: 22000, rotation_deg_s3: 8000}
  soft_limits: {x: [-650, 650], y: [-650, 650], z: [0, 950]}   # control point in the robot frame; reach of the flange grown by 150 mm, z not below the floor
gripper:
  joints: [gripper_finger_joint, gripper_finger_mirror_joint]   # [axis, mirror]
  closed_mm: 0.0        # finger joint position at 0 % (jaws 2 mm apart)
  open_mm: 20.0         # at 100 % (jaws 42 mm apart)
  max_speed_mm_s: 50.0
  max_force_n: 40.0     # class of the Schunk EGP 40 / Robotiq Hand-E
