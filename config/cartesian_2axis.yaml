# cartesian_2axis: XY table, class of the Yamaha XY-X / IAI ICSA2 (600 x 400 mm, 1000 mm/s, 0.35 G);
#   J1 = X, J2 = Y of the arm frame, the tool at a fixed height z = 410 mm, pointing down.
# Units: joint values in the joint's ACT unit (deg or mm), speeds per second, times in s,
# efforts in N m (revolute) or N (prismatic); Cartesian values in mm and deg.
# Soft limits below are the catalogue ranges; the URDF (hard) limits are 2 deg / 2 mm wider.
name: cartesian_2axis
kind: cartesian
axis_num: 2
manufacturer: act_interface project (simulated)
type: XY table 600 x 400 mm (Yamaha XY-X class)
urdf: urdf/cartesian_2axis.urdf
frames:
  base_link: base_link
  flange_link: flange_plate
  shoulder_link: null
  elbow_link: null
  wrist_link: null
cmd_cycle_ms: 10
queue_depth: 16
joints:   # ACT order J1..Jn (URDF joint names)
  - {name: J1, kind: prismatic, unit: mm, soft_limits: [0, 600], max_speed: 1000, min_accel_time: 0.3, max_jerk: 15000, max_effort: 200}
  - {name: J2, kind: prismatic, unit: mm, soft_limits: [0, 400], max_speed: 1000, min_accel_time: 0.3, max_jerk: 15000, max_effort: 200}
home: [300, 200]
cartesian:
  max_speed: {translation_mm_s: 1000, rotation_deg_s: 90}
  min_accel_time: 0.3
  max_jerk: {translation_mm_s3: 15000, rotation_deg_s3: 1300}
  soft_limits: {x: [-150, 750], y: [-150, 550], z: [260, 560]}   # control point in the robot frame; reach of the flange grown by 150 mm, z not below the floor
gripper:
  joints: [gripper_finger_joint, gripper_finger_mirror_joint]   # [axis, mirror]
  closed_mm: 0.0        # finger joint position at 0 % (jaws 2 mm apart)
  open_mm: 20.0         # at 100 % (jaws 42 mm apart)
  max_speed_mm_s: 50.0
  max_force_n: 40.0     # class of the Schunk EGP 40 / Robotiq Hand-E
