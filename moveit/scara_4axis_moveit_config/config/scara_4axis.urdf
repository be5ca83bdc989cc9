<?xml version="1.0"?>
<robot name="scara_4axis">
  <!-- Published by act_interface (robot_description): the config URDF with the REP 199 frames it lacked (base_link_inertia, base, flange, tool0) and the mirrored gripper fingers as mimic joints; no frame prefix (TF has it). -->
  <material name="grey">
    <color rgba="0.7 0.7 0.72 1" />
  </material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.201" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.1" length="0.398" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.201" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.1" length="0.398" />
      </geometry>
    </collision>
  </link>
  <joint name="J1" type="revolute">
    <parent link="base_link" />
    <child link="link1" />
    <origin xyz="0 0 0.42" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-2.303834612632515" upper="2.303834612632515" effort="100.0" velocity="5.3" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.175 0 0.025" rpy="0 0 0" />
      <mass value="6.0" />
      <inertia ixx="0.00625" ixy="0" ixz="0" iyy="0.1025" iyz="0" izz="0.10625" />
    </inertial>
    <visual>
      <origin xyz="0.175 0 0.025" rpy="0 0 0" />
      <geometry>
        <box size="0.45 0.1 0.05" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0.175 0 0.025" rpy="0 0 0" />
      <geometry>
        <box size="0.45 0.1 0.05" />
      </geometry>
    </collision>
  </link>
  <joint name="J2" type="revolute">
    <parent link="link1" />
    <child link="link2" />
    <origin xyz="0.35 0 0.06" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-2.5656340004316647" upper="2.5656340004316647" effort="50.0" velocity="7.9" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.125 0 0.025" rpy="0 0 0" />
      <mass value="3.5" />
      <inertia ixx="0.0025958333" ixy="0" ixz="0" iyy="0.036458333" iyz="0" izz="0.037595833" />
    </inertial>
    <visual>
      <origin xyz="0.125 0 0.025" rpy="0 0 0" />
      <geometry>
        <box size="0.35 0.08 0.05" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0.125 0 0.025" rpy="0 0 0" />
      <geometry>
        <box size="0.35 0.08 0.05" />
      </geometry>
    </collision>
  </link>
  <joint name="J3" type="prismatic">
    <parent link="link2" />
    <child link="shaft" />
    <origin xyz="0.25 0 -0.13" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-0.202" upper="0.002" effort="150.0" velocity="1.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="shaft">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0" />
      <mass value="0.8" />
      <inertia ixx="0.0060288" ixy="0" ixz="0" iyy="0.0060288" iyz="0" izz="5.76e-05" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.012" length="0.3" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.012" length="0.3" />
      </geometry>
    </collision>
  </link>
  <joint name="J4" type="revolute">
    <parent link="shaft" />
    <child link="link4" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-6.318091892219472" upper="6.318091892219472" effort="10.0" velocity="30.0" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 -0.007" rpy="0 0 0" />
      <mass value="0.2" />
      <inertia ixx="3.2916667e-05" ixy="0" ixz="0" iyy="3.2916667e-05" iyz="0" izz="6.25e-05" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.007" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.025" length="0.01" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.007" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.025" length="0.01" />
      </geometry>
    </collision>
  </link>
  <joint name="flange_mount" type="fixed">
    <parent link="link4" />
    <child link="flange_plate" />
    <origin xyz="0 0 -0.015" rpy="3.141592653589793 0 0" />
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
      <origin xyz="0 0 0.201" rpy="0 0 0" />
      <mass value="20.0" />
      <inertia ixx="0.31400667" ixy="0" ixz="0" iyy="0.31400667" iyz="0" izz="0.1" />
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
