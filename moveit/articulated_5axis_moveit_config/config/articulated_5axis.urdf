<?xml version="1.0"?>
<robot name="articulated_5axis">
  <!-- Published by act_interface (robot_description): the config URDF with the REP 199 frames it lacked (base_link_inertia, base, flange, tool0) and the mirrored gripper fingers as mimic joints; no frame prefix (TF has it). -->
  <material name="grey">
    <color rgba="0.7 0.7 0.72 1" />
  </material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.091" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.08" length="0.178" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.091" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.08" length="0.178" />
      </geometry>
    </collision>
  </link>
  <joint name="J1" type="revolute">
    <parent link="base_link" />
    <child link="link1" />
    <origin xyz="0 0 0.19" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-2.652900463031381" upper="2.652900463031381" effort="40.0" velocity="3.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.035" rpy="0 0 0" />
      <mass value="3.0" />
      <inertia ixx="0.003725" ixy="0" ixz="0" iyy="0.003725" iyz="0" izz="0.005" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0" />
      <geometry>
        <box size="0.1 0.1 0.07" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.035" rpy="0 0 0" />
      <geometry>
        <box size="0.1 0.1 0.07" />
      </geometry>
    </collision>
  </link>
  <joint name="J2" type="revolute">
    <parent link="link1" />
    <child link="link2" />
    <origin xyz="0 0 0.10999999999999999" rpy="0 0 0" />
    <axis xyz="0 1.0 0" />
    <limit lower="-1.0821041362364843" upper="2.129301687433082" effort="40.0" velocity="1.6" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0" />
      <mass value="2.0" />
      <inertia ixx="0.0052333333" ixy="0" ixz="0" iyy="0.0054166667" iyz="0" izz="0.0010166667" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0" />
      <geometry>
        <box size="0.06 0.05 0.17" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.125" rpy="0 0 0" />
      <geometry>
        <box size="0.06 0.05 0.17" />
      </geometry>
    </collision>
  </link>
  <joint name="J3" type="revolute">
    <parent link="link2" />
    <child link="link3" />
    <origin xyz="0 0 0.25" rpy="0 0 0" />
    <axis xyz="0 1.0 0" />
    <limit lower="-1.9547687622336491" upper="2.129301687433082" effort="20.0" velocity="2.4" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0" />
      <mass value="1.2" />
      <inertia ixx="0.0012025" ixy="0" ixz="0" iyy="0.00125" iyz="0" izz="0.0004525" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0" />
      <geometry>
        <box size="0.05 0.045 0.1" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.08" rpy="0 0 0" />
      <geometry>
        <box size="0.05 0.045 0.1" />
      </geometry>
    </collision>
  </link>
  <joint name="J4" type="revolute">
    <parent link="link3" />
    <child link="link4" />
    <origin xyz="0 0 0.16" rpy="0 0 0" />
    <axis xyz="0 1.0 0" />
    <limit lower="-2.129301687433082" upper="2.129301687433082" effort="8.0" velocity="3.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0" />
      <mass value="0.4" />
      <inertia ixx="8.3333333e-05" ixy="0" ixz="0" iyy="8.3333333e-05" iyz="0" izz="0.00010666667" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0" />
      <geometry>
        <box size="0.04 0.04 0.03" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0" />
      <geometry>
        <box size="0.04 0.04 0.03" />
      </geometry>
    </collision>
  </link>
  <joint name="J5" type="revolute">
    <parent link="link4" />
    <child link="link5" />
    <origin xyz="0 0 0.05" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-3.5255650890285457" upper="3.5255650890285457" effort="4.0" velocity="3.7" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.007" rpy="0 0 0" />
      <mass value="0.1" />
      <inertia ixx="1.0833333e-05" ixy="0" ixz="0" iyy="1.0833333e-05" iyz="0" izz="2e-05" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.007" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.02" length="0.01" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.007" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.02" length="0.01" />
      </geometry>
    </collision>
  </link>
  <joint name="flange_mount" type="fixed">
    <parent link="link5" />
    <child link="flange_plate" />
    <origin xyz="0 0 0.021999999999999992" rpy="0 0 0" />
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
      <origin xyz="0 0 0.091" rpy="0 0 0" />
      <mass value="8.0" />
      <inertia ixx="0.033922667" ixy="0" ixz="0" iyy="0.033922667" iyz="0" izz="0.0256" />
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
