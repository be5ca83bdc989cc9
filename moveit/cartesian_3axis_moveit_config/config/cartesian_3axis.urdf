<?xml version="1.0"?>
<robot name="cartesian_3axis">
  <!-- Published by act_interface (robot_description): the config URDF with the REP 199 frames it lacked (base_link_inertia, base, flange, tool0) and the mirrored gripper fingers as mimic joints; no frame prefix (TF has it). -->
  <material name="grey">
    <color rgba="0.7 0.7 0.72 1" />
  </material>
  <link name="base_link">
    <visual>
      <origin xyz="0.255 -0.1 0.89" rpy="0 0 0" />
      <geometry>
        <box size="1.05 0.1 0.06" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0.255 -0.1 0.89" rpy="0 0 0" />
      <geometry>
        <box size="1.05 0.1 0.06" />
      </geometry>
    </collision>
    <visual>
      <origin xyz="-0.25 -0.1 0.461" rpy="0 0 0" />
      <geometry>
        <box size="0.08 0.08 0.918" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="-0.25 -0.1 0.461" rpy="0 0 0" />
      <geometry>
        <box size="0.08 0.08 0.918" />
      </geometry>
    </collision>
    <visual>
      <origin xyz="0.76 -0.1 0.461" rpy="0 0 0" />
      <geometry>
        <box size="0.08 0.08 0.918" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0.76 -0.1 0.461" rpy="0 0 0" />
      <geometry>
        <box size="0.08 0.08 0.918" />
      </geometry>
    </collision>
  </link>
  <joint name="J1" type="prismatic">
    <parent link="base_link" />
    <child link="x_carriage" />
    <origin xyz="-0.09 -0.1 0.8200000000000001" rpy="0 0 0" />
    <axis xyz="1.0 0 0" />
    <limit lower="-0.002" upper="0.602" effort="200.0" velocity="1.0" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="x_carriage">
    <inertial>
      <origin xyz="0 0.25 -0.06" rpy="0 0 0" />
      <mass value="3.0" />
      <inertia ixx="0.090625" ixy="0" ixz="0" iyy="0.003125" iyz="0" izz="0.0925" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <box size="0.14 0.12 0.05" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <box size="0.14 0.12 0.05" />
      </geometry>
    </collision>
    <visual>
      <origin xyz="0 0.25 -0.06" rpy="0 0 0" />
      <geometry>
        <box size="0.1 0.6 0.05" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0.25 -0.06" rpy="0 0 0" />
      <geometry>
        <box size="0.1 0.6 0.05" />
      </geometry>
    </collision>
  </link>
  <joint name="J2" type="prismatic">
    <parent link="x_carriage" />
    <child link="y_carriage" />
    <origin xyz="0 0.1 -0.12" rpy="0 0 0" />
    <axis xyz="0 1.0 0" />
    <limit lower="-0.002" upper="0.402" effort="200.0" velocity="1.0" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="y_carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="1.2" />
      <inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.00125" iyz="0" izz="0.002" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <box size="0.1 0.1 0.05" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <box size="0.1 0.1 0.05" />
      </geometry>
    </collision>
  </link>
  <joint name="J3" type="prismatic">
    <parent link="y_carriage" />
    <child link="z_slider" />
    <origin xyz="0.09 0 -0.55" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-0.002" upper="0.252" effort="150.0" velocity="0.8" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="z_slider">
    <inertial>
      <origin xyz="0 0 0.185" rpy="0 0 0" />
      <mass value="1.5" />
      <inertia ixx="0.015625" ixy="0" ixz="0" iyy="0.015625" iyz="0" izz="0.000625" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.185" rpy="0 0 0" />
      <geometry>
        <box size="0.05 0.05 0.35" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.185" rpy="0 0 0" />
      <geometry>
        <box size="0.05 0.05 0.35" />
      </geometry>
    </collision>
  </link>
  <joint name="flange_mount" type="fixed">
    <parent link="z_slider" />
    <child link="flange_plate" />
    <origin xyz="0 0 0" rpy="3.141592653589793 0 0" />
  </joint>
  <link name="flange_plate">
    <inertial>
      <origin xyz="0 0 0.004" rpy="0 0 0" />
      <mass value="0.05" />
      <inertia ixx="1.1516667e-05" ixy="0" ixz="0" iyy="1.1516667e-05" iyz="0" izz="2.25e-05" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.004" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.03" length="0.008" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.004" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.03" length="0.008" />
      </geometry>
    </collision>
  </link>
  <joint name="gripper_mount" type="fixed">
    <parent link="flange_plate" />
    <child link="gripper_body" />
    <origin xyz="0 0 0.012" rpy="0 0 0" />
  </joint>
  <link name="gripper_body">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0" />
      <mass value="0.3" />
      <inertia ixx="6.25e-05" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001825" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0" />
      <geometry>
        <box size="0.08 0.03 0.04" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0" />
      <geometry>
        <box size="0.08 0.03 0.04" />
      </geometry>
    </collision>
  </link>
  <joint name="gripper_finger_joint" type="prismatic">
    <parent link="gripper_body" />
    <child link="gripper_finger" />
    <origin xyz="0 0.001 0.042" rpy="0 0 0" />
    <axis xyz="0 1.0 0" />
    <limit lower="0" upper="0.02" effort="40.0" velocity="0.05" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="gripper_finger">
    <inertial>
      <origin xyz="0 0.005 0.027" rpy="0 0 0" />
      <mass value="0.05" />
      <inertia ixx="1.0833333e-05" ixy="0" ixz="0" iyy="1.2083333e-05" iyz="0" izz="2.0833333e-06" />
    </inertial>
    <visual>
      <origin xyz="0 0.005 0.027" rpy="0 0 0" />
      <geometry>
        <box size="0.02 0.01 0.05" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0.005 0.027" rpy="0 0 0" />
      <geometry>
        <box size="0.02 0.01 0.05" />
      </geometry>
    </collision>
  </link>
  <joint name="gripper_finger_mirror_joint" type="prismatic">
    <parent link="gripper_body" />
    <child link="gripper_finger_mirror" />
    <origin xyz="0 -0.001 0.042" rpy="0 0 0" />
    <axis xyz="0 -1.0 0" />
    <limit lower="0" upper="0.02" effort="40.0" velocity="0.05" />
    <dynamics damping="0.0" friction="0.0" />
    <mimic joint="gripper_finger_joint" multiplier="1" offset="0" />
  </joint>
  <link name="gripper_finger_mirror">
    <inertial>
      <origin xyz="0 -0.005 0.027" rpy="0 0 0" />
      <mass value="0.05" />
      <inertia ixx="1.0833333e-05" ixy="0" ixz="0" iyy="1.2083333e-05" iyz="0" izz="2.0833333e-06" />
    </inertial>
    <visual>
      <origin xyz="0 -0.005 0.027" rpy="0 0 0" />
      <geometry>
        <box size="0.02 0.01 0.05" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 -0.005 0.027" rpy="0 0 0" />
      <geometry>
        <box size="0.02 0.01 0.05" />
      </geometry>
    </collision>
  </link>
  <link name="base_link_inertia">
    <inertial>
      <origin xyz="0.255 -0.1 0.89" rpy="0 0 0" />
      <mass value="25.0" />
      <inertia ixx="0.028333333" ixy="0" ixz="0" iyy="2.304375" iyz="0" izz="2.3177083" />
    </inertial>
  </link>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link" />
    <child link="base_link_inertia" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
  </joint>
  <link name="base" />
  <joint name="base_link-base" type="fixed">
    <parent link="base_link" />
    <child link="base" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
  </joint>
  <link name="flange" />
  <joint name="flange_plate-flange" type="fixed">
    <parent link="flange_plate" />
    <child link="flange" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -1.5707963267948966 0.0" />
  </joint>
  <link name="tool0" />
  <joint name="flange-tool0" type="fixed">
    <parent link="flange" />
    <child link="tool0" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 0.0" />
  </joint>
</robot>
