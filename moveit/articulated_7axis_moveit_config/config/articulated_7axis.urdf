<?xml version="1.0"?>
<robot name="articulated_7axis">
  <!-- Published by act_interface (robot_description): the config URDF with the REP 199 frames it lacked (base_link_inertia, base, flange, tool0) and the mirrored gripper fingers as mimic joints; no frame prefix (TF has it). -->
  <material name="grey">
    <color rgba="0.7 0.7 0.72 1" />
  </material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.075" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.1" length="0.146" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.075" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.1" length="0.146" />
      </geometry>
    </collision>
  </link>
  <joint name="J1" type="revolute">
    <parent link="base_link" />
    <child link="link1" />
    <origin xyz="0 0 0.1575" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-3.001966313430247" upper="3.001966313430247" effort="320.0" velocity="1.5" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0" />
      <mass value="3.5" />
      <inertia ixx="0.012716667" ixy="0" ixz="0" iyy="0.012716667" iyz="0" izz="0.008575" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.07" length="0.17" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.07" length="0.17" />
      </geometry>
    </collision>
  </link>
  <joint name="J2" type="revolute">
    <parent link="link1" />
    <child link="link2" />
    <origin xyz="0 0 0.20249999999999999" rpy="0 0 0" />
    <axis xyz="0 1.0 0" />
    <limit lower="-2.129301687433082" upper="2.129301687433082" effort="320.0" velocity="1.5" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.11" rpy="0 0 0" />
      <mass value="3.5" />
      <inertia ixx="0.01085" ixy="0" ixz="0" iyy="0.01085" iyz="0" izz="0.008575" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.11" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.07" length="0.15" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.11" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.07" length="0.15" />
      </geometry>
    </collision>
  </link>
  <joint name="J3" type="revolute">
    <parent link="link2" />
    <child link="link3" />
    <origin xyz="0 0 0.2045" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-3.001966313430247" upper="3.001966313430247" effort="176.0" velocity="1.75" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.105" rpy="0 0 0" />
      <mass value="3.0" />
      <inertia ixx="0.01126875" ixy="0" ixz="0" iyy="0.01126875" iyz="0" izz="0.0063375" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.105" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.065" length="0.18" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.105" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.065" length="0.18" />
      </geometry>
    </collision>
  </link>
  <joint name="J4" type="revolute">
    <parent link="link3" />
    <child link="link4" />
    <origin xyz="0 0 0.2155" rpy="0 0 0" />
    <axis xyz="0 -1.0 0" />
    <limit lower="-2.129301687433082" upper="2.129301687433082" effort="176.0" velocity="1.31" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.11" rpy="0 0 0" />
      <mass value="2.8" />
      <inertia ixx="0.0075308333" ixy="0" ixz="0" iyy="0.0075308333" iyz="0" izz="0.005915" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.11" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.065" length="0.14" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.11" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.065" length="0.14" />
      </geometry>
    </collision>
  </link>
  <joint name="J5" type="revolute">
    <parent link="link4" />
    <child link="link5" />
    <origin xyz="0 0 0.1845" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-3.001966313430247" upper="3.001966313430247" effort="110.0" velocity="2.27" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0" />
      <mass value="2.2" />
      <inertia ixx="0.0072783333" ixy="0" ixz="0" iyy="0.0072783333" iyz="0" izz="0.00396" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.06" length="0.17" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.06" length="0.17" />
      </geometry>
    </collision>
  </link>
  <joint name="J6" type="revolute">
    <parent link="link5" />
    <child link="link6" />
    <origin xyz="0 0 0.21550000000000002" rpy="0 0 0" />
    <axis xyz="0 1.0 0" />
    <limit lower="-2.129301687433082" upper="2.129301687433082" effort="40.0" velocity="2.36" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="2.0" />
      <inertia ixx="0.0019291667" ixy="0" ixz="0" iyy="0.0019291667" iyz="0" izz="0.003025" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.055" length="0.05" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.055" length="0.05" />
      </geometry>
    </collision>
  </link>
  <joint name="J7" type="revolute">
    <parent link="link6" />
    <child link="link7" />
    <origin xyz="0 0 0.081" rpy="0 0 0" />
    <axis xyz="0 0 1.0" />
    <limit lower="-3.0892327760299634" upper="3.0892327760299634" effort="40.0" velocity="2.36" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0 0 0.022" rpy="0 0 0" />
      <mass value="0.4" />
      <inertia ixx="0.00019" ixy="0" ixz="0" iyy="0.00019" iyz="0" izz="0.00032" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.022" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.04" length="0.03" />
      </geometry>
      <material name="grey" />
    </visual>
    <collision>
      <origin xyz="0 0 0.022" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.04" length="0.03" />
      </geometry>
    </collision>
  </link>
  <joint name="flange_mount" type="fixed">
    <parent link="link7" />
    <child link="flange_plate" />
    <origin xyz="0 0 0.045" rpy="0 0 0" />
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
      <origin xyz="0 0 0.075" rpy="0 0 0" />
      <mass value="12.0" />
      <inertia ixx="0.051316" ixy="0" ixz="0" iyy="0.051316" iyz="0" izz="0.06" />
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
