# cartesian_1axis: linear slider, class of the IAI RCS3-SA8C (lead 20 mm) / Yamaha GX: 800 mm stroke,
#   800 mm/s, about 0.3 G; carriage hung under a beam at 0.5 m, gripper pointing down.
# Units: joint values in the joint's ACT unit (deg or mm), speeds per second, times in s,
# efforts in N m (revolute) or N (prismatic); Cartesian values in mm and deg.
# Soft limits below are the catalogue ranges; the URDF (hard) limits are 2 deg / 2 mm wider.
name: cartesian_1axis
kind: cartesian
axis_num: 1
manufacturer: act_interface project (simulated)
type: linear slider 800 mm (IAI RCS3-SA8C class)
urdf: urdf/cartesian_1axis.urdf
frames:
  base_link: base_link
  flange_link: flange_plate
  shoulder_link: null
  elbow_link: null
  wrist_link: null
cmd_cycle_ms: 10
queue_depth: 16
joints:   # ACT order J1..Jn (URDF joint names)
  - {name: J1, kind: prismatic, unit: mm, soft_limits: [0, 800], max_speed: 800, min_accel_time: 0.27, max_jerk: 12000, max_effort: 200}
home: [400]
cartesian:
  max_speed: {translation_mm_s: 800, rotation_deg_s: 90}
  min_accel_time: 0.27
  max_jerk: {translation_mm_s3: 12000, rotation_deg_s3: 1300}
  soft_limits: {x: [-150, 950], y: [-150, 150], z: [315, 615]}   # control point in the robot frame; reach of the flange grown by 150 mm, z not below the floor
gripper:
  joints: [gripper_finger_joint, gripper_finger_mirror_joint]   # [axis, mirror]
  closed_mm: 0.0        # finger joint position at 0 % (jaws 2 mm apart)
  open_mm: 20.0         # at 100 % (jaws 42 mm apart)
  max_speed_mm_s: 50.0
  max_force_n: 40.0     # class of the Schunk EGP 40 / Robotiq Hand-E
