# scara_4axis: SCARA R, R, P, R, class of the Yamaha YK600XG / Epson T6 (arms 350 + 250 mm,
#   J3 stroke 200 mm downwards as Epson: 0 at the top, negative down; J4 +-360 deg).
# Units: joint values in the joint's ACT unit (deg or mm), speeds per second, times in s,
# efforts in N m (revolute) or N (prismatic); Cartesian values in mm and deg.
# Soft limits below are the catalogue ranges; the URDF (hard) limits are 2 deg / 2 mm wider.
name: scara_4axis
kind: scara
axis_num: 4
manufacturer: act_interface project (simulated)
type: SCARA 600 mm (Yamaha YK600XG class)
urdf: urdf/scara_4axis.urdf
frames:
  base_link: base_link
  flange_link: flange_plate
  shoulder_link: null
  elbow_link: null
  wrist_link: null
cmd_cycle_ms: 8
queue_depth: 16
joints:   # ACT order J1..Jn (URDF joint names)
  - {name: J1, kind: revolute, unit: deg, soft_limits: [-130, 130], max_speed: 300, min_accel_time: 0.25, max_jerk: 19000, max_effort: 100}
  - {name: J2, kind: revolute, unit: deg, soft_limits: [-145, 145], max_speed: 450, min_accel_time: 0.25, max_jerk: 29000, max_effort: 50}
  - {name: J3, kind: prismatic, unit: mm, soft_limits: [-200, 0], max_speed: 1100, min_accel_time: 0.25, max_jerk: 70000, max_effort: 150}
  - {name: J4, kind: revolute, unit: deg, soft_limits: [-360, 360], max_speed: 1700, min_accel_time: 0.25, max_jerk: 110000, max_effort: 10}
home: [0, 60, -100, 0]
cartesian:
  max_speed: {translation_mm_s: 2000, rotation_deg_s: 720}
  min_accel_time: 0.25
  max_jerk: {translation_mm_s3: 128000, rotation_deg_s3: 46000}
  soft_limits: {x: [-750, 750], y: [-750, 750], z: [0, 485]}   # control point in the robot frame; reach of the flange grown by 150 mm, z not below the floor
gripper:
  joints: [gripper_finger_joint, gripper_finger_mirror_joint]   # [axis, mirror]
  closed_mm: 0.0        # finger joint position at 0 % (jaws 2 mm apart)
  open_mm: 20.0         # at 100 % (jaws 42 mm apart)
  max_speed_mm_s: 50.0
  max_force_n: 40.0     # class of the Schunk EGP 40 / Robotiq Hand-E
