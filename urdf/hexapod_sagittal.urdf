<?xml version="1.0" ?>
<!--
  Hexapod with mammal-like sagittal legs (hexdyn's second leg design).

  Each leg, like a leg of Solo-12 or ANYmal:
    joint 1 (haa, hip abduction/adduction): about the body x axis, at the hip;
    joint 2 (hfe, hip flexion/extension):   about y, an abduction_offset outwards of the hip;
    joint 3 (kfe, knee flexion/extension):  about y, thigh_length below joint 2;
    foot frame: shank_length below joint 3 (the centre of the foot sphere is the contact point).
  At zero angles the leg hangs straight down. Positive hfe swings the thigh backwards, the knee
  bends with negative kfe only (the knee points backwards, as on Go1 and A1), so the leg has one
  inverse-kinematics branch within its limits. Right legs mirror the left ones: the abduction
  offset points to -y and the haa limits are mirrored (lower_right = -upper_left).

  This is not the 3R pattern of the paper's DH tables (joint axes along z), so hexdyn solves its
  inverse kinematics numerically (hexdyn.numeric_ik). Every quantity is an xacro argument; SI
  units, radians. Links are solid primitives (box trunk, cylinder hip, thigh and shank, sphere
  foot) whose inertias are computed from their mass and size about their centres of mass.
-->
<!-- Rendered by hexdyn from xacro/hexapod_sagittal.urdf.xacro. Do not edit: change the xacro or use 'hexdyn urdf' with its set option. Parameters differing from the defaults: none -->
<robot name="hexapod_sagittal">
  <material name="trunk_orange">
    <color rgba="0.95 0.45 0.10 1.0"/>
  </material>
  <material name="hip_blue">
    <color rgba="0.15 0.35 0.85 1.0"/>
  </material>
  <material name="thigh_grey">
    <color rgba="0.30 0.30 0.35 1.0"/>
  </material>
  <material name="shank_teal">
    <color rgba="0.10 0.65 0.60 1.0"/>
  </material>
  <material name="foot_black">
    <color rgba="0.05 0.05 0.05 1.0"/>
  </material>
  <link name="trunk">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.00464" ixy="0" ixz="0" iyy="0.050719999999999994" iyz="0" izz="0.053919999999999996"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <box size="0.50 0.14 0.06"/>
      </geometry>
      <material name="trunk_orange"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <box size="0.50 0.14 0.06"/>
      </geometry>
    </collision>
  </link>
  <joint name="front_left_haa" type="revolute">
    <parent link="trunk"/>
    <child link="front_left_hip"/>
    <origin rpy="0 0 0" xyz="0.21 0.07 0.0"/>
    <axis xyz="1 0 0"/>
    <limit effort="4.0" lower="-0.5235987755982988" upper="0.7853981633974483" velocity="8.0"/>
  </joint>
  <link name="front_left_hip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.02 0"/>
      <mass value="0.10"/>
      <inertia ixx="2.3333333333333336e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2.3333333333333336e-05"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0.02 0"/>
      <geometry>
        <cylinder length="0.04" radius="0.02"/>
      </geometry>
      <material name="hip_blue"/>
    </visual>
  </link>
  <joint name="front_left_hfe" type="revolute">
    <parent link="front_left_hip"/>
    <child link="front_left_thigh"/>
    <origin rpy="0 0 0" xyz="0 0.04 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-1.2217304763960306" upper="2.6179938779914944" velocity="8.0"/>
  </joint>
  <link name="front_left_thigh">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.12"/>
      <inertia ixx="0.00017332" ixy="0" ixz="0" iyy="0.00017332" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.012"/>
      </geometry>
      <material name="thigh_grey"/>
    </visual>
  </link>
  <joint name="front_left_kfe" type="revolute">
    <parent link="front_left_thigh"/>
    <child link="front_left_shank"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.08726646259971647" velocity="8.0"/>
  </joint>
  <link name="front_left_shank">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.06"/>
      <inertia ixx="8.546000000000003e-05" ixy="0" ixz="0" iyy="8.546000000000003e-05" iyz="0" izz="1.92e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.008"/>
      </geometry>
      <material name="shank_teal"/>
    </visual>
  </link>
  <joint name="front_left_foot_joint" type="fixed">
    <parent link="front_left_shank"/>
    <child link="front_left_foot"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
  </joint>
  <link name="front_left_foot">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.0000000000000003e-07" ixy="0" ixz="0" iyy="4.0000000000000003e-07" iyz="0" izz="4.0000000000000003e-07"/>
    </inertial>
    <visual>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>
  <joint name="front_right_haa" type="revolute">
    <parent link="trunk"/>
    <child link="front_right_hip"/>
    <origin rpy="0 0 0" xyz="0.21 -0.07 0.0"/>
    <axis xyz="1 0 0"/>
    <limit effort="4.0" lower="-0.7853981633974483" upper="0.5235987755982988" velocity="8.0"/>
  </joint>
  <link name="front_right_hip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.02 0"/>
      <mass value="0.10"/>
      <inertia ixx="2.3333333333333336e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2.3333333333333336e-05"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 -0.02 0"/>
      <geometry>
        <cylinder length="0.04" radius="0.02"/>
      </geometry>
      <material name="hip_blue"/>
    </visual>
  </link>
  <joint name="front_right_hfe" type="revolute">
    <parent link="front_right_hip"/>
    <child link="front_right_thigh"/>
    <origin rpy="0 0 0" xyz="0 -0.04 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-1.2217304763960306" upper="2.6179938779914944" velocity="8.0"/>
  </joint>
  <link name="front_right_thigh">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.12"/>
      <inertia ixx="0.00017332" ixy="0" ixz="0" iyy="0.00017332" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.012"/>
      </geometry>
      <material name="thigh_grey"/>
    </visual>
  </link>
  <joint name="front_right_kfe" type="revolute">
    <parent link="front_right_thigh"/>
    <child link="front_right_shank"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.08726646259971647" velocity="8.0"/>
  </joint>
  <link name="front_right_shank">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.06"/>
      <inertia ixx="8.546000000000003e-05" ixy="0" ixz="0" iyy="8.546000000000003e-05" iyz="0" izz="1.92e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.008"/>
      </geometry>
      <material name="shank_teal"/>
    </visual>
  </link>
  <joint name="front_right_foot_joint" type="fixed">
    <parent link="front_right_shank"/>
    <child link="front_right_foot"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
  </joint>
  <link name="front_right_foot">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.0000000000000003e-07" ixy="0" ixz="0" iyy="4.0000000000000003e-07" iyz="0" izz="4.0000000000000003e-07"/>
    </inertial>
    <visual>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>
  <joint name="middle_left_haa" type="revolute">
    <parent link="trunk"/>
    <child link="middle_left_hip"/>
    <origin rpy="0 0 0" xyz="0.0 0.07 0.0"/>
    <axis xyz="1 0 0"/>
    <limit effort="4.0" lower="-0.5235987755982988" upper="0.7853981633974483" velocity="8.0"/>
  </joint>
  <link name="middle_left_hip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.02 0"/>
      <mass value="0.10"/>
      <inertia ixx="2.3333333333333336e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2.3333333333333336e-05"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0.02 0"/>
      <geometry>
        <cylinder length="0.04" radius="0.02"/>
      </geometry>
      <material name="hip_blue"/>
    </visual>
  </link>
  <joint name="middle_left_hfe" type="revolute">
    <parent link="middle_left_hip"/>
    <child link="middle_left_thigh"/>
    <origin rpy="0 0 0" xyz="0 0.04 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-1.2217304763960306" upper="2.6179938779914944" velocity="8.0"/>
  </joint>
  <link name="middle_left_thigh">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.12"/>
      <inertia ixx="0.00017332" ixy="0" ixz="0" iyy="0.00017332" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.012"/>
      </geometry>
      <material name="thigh_grey"/>
    </visual>
  </link>
  <joint name="middle_left_kfe" type="revolute">
    <parent link="middle_left_thigh"/>
    <child link="middle_left_shank"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.08726646259971647" velocity="8.0"/>
  </joint>
  <link name="middle_left_shank">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.06"/>
      <inertia ixx="8.546000000000003e-05" ixy="0" ixz="0" iyy="8.546000000000003e-05" iyz="0" izz="1.92e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.008"/>
      </geometry>
      <material name="shank_teal"/>
    </visual>
  </link>
  <joint name="middle_left_foot_joint" type="fixed">
    <parent link="middle_left_shank"/>
    <child link="middle_left_foot"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
  </joint>
  <link name="middle_left_foot">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.0000000000000003e-07" ixy="0" ixz="0" iyy="4.0000000000000003e-07" iyz="0" izz="4.0000000000000003e-07"/>
    </inertial>
    <visual>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>
  <joint name="middle_right_haa" type="revolute">
    <parent link="trunk"/>
    <child link="middle_right_hip"/>
    <origin rpy="0 0 0" xyz="0.0 -0.07 0.0"/>
    <axis xyz="1 0 0"/>
    <limit effort="4.0" lower="-0.7853981633974483" upper="0.5235987755982988" velocity="8.0"/>
  </joint>
  <link name="middle_right_hip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.02 0"/>
      <mass value="0.10"/>
      <inertia ixx="2.3333333333333336e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2.3333333333333336e-05"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 -0.02 0"/>
      <geometry>
        <cylinder length="0.04" radius="0.02"/>
      </geometry>
      <material name="hip_blue"/>
    </visual>
  </link>
  <joint name="middle_right_hfe" type="revolute">
    <parent link="middle_right_hip"/>
    <child link="middle_right_thigh"/>
    <origin rpy="0 0 0" xyz="0 -0.04 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-1.2217304763960306" upper="2.6179938779914944" velocity="8.0"/>
  </joint>
  <link name="middle_right_thigh">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.12"/>
      <inertia ixx="0.00017332" ixy="0" ixz="0" iyy="0.00017332" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.012"/>
      </geometry>
      <material name="thigh_grey"/>
    </visual>
  </link>
  <joint name="middle_right_kfe" type="revolute">
    <parent link="middle_right_thigh"/>
    <child link="middle_right_shank"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.08726646259971647" velocity="8.0"/>
  </joint>
  <link name="middle_right_shank">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.06"/>
      <inertia ixx="8.546000000000003e-05" ixy="0" ixz="0" iyy="8.546000000000003e-05" iyz="0" izz="1.92e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.008"/>
      </geometry>
      <material name="shank_teal"/>
    </visual>
  </link>
  <joint name="middle_right_foot_joint" type="fixed">
    <parent link="middle_right_shank"/>
    <child link="middle_right_foot"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
  </joint>
  <link name="middle_right_foot">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.0000000000000003e-07" ixy="0" ixz="0" iyy="4.0000000000000003e-07" iyz="0" izz="4.0000000000000003e-07"/>
    </inertial>
    <visual>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>
  <joint name="rear_left_haa" type="revolute">
    <parent link="trunk"/>
    <child link="rear_left_hip"/>
    <origin rpy="0 0 0" xyz="-0.21 0.07 0.0"/>
    <axis xyz="1 0 0"/>
    <limit effort="4.0" lower="-0.5235987755982988" upper="0.7853981633974483" velocity="8.0"/>
  </joint>
  <link name="rear_left_hip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.02 0"/>
      <mass value="0.10"/>
      <inertia ixx="2.3333333333333336e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2.3333333333333336e-05"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 0.02 0"/>
      <geometry>
        <cylinder length="0.04" radius="0.02"/>
      </geometry>
      <material name="hip_blue"/>
    </visual>
  </link>
  <joint name="rear_left_hfe" type="revolute">
    <parent link="rear_left_hip"/>
    <child link="rear_left_thigh"/>
    <origin rpy="0 0 0" xyz="0 0.04 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-1.2217304763960306" upper="2.6179938779914944" velocity="8.0"/>
  </joint>
  <link name="rear_left_thigh">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.12"/>
      <inertia ixx="0.00017332" ixy="0" ixz="0" iyy="0.00017332" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.012"/>
      </geometry>
      <material name="thigh_grey"/>
    </visual>
  </link>
  <joint name="rear_left_kfe" type="revolute">
    <parent link="rear_left_thigh"/>
    <child link="rear_left_shank"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.08726646259971647" velocity="8.0"/>
  </joint>
  <link name="rear_left_shank">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.06"/>
      <inertia ixx="8.546000000000003e-05" ixy="0" ixz="0" iyy="8.546000000000003e-05" iyz="0" izz="1.92e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.008"/>
      </geometry>
      <material name="shank_teal"/>
    </visual>
  </link>
  <joint name="rear_left_foot_joint" type="fixed">
    <parent link="rear_left_shank"/>
    <child link="rear_left_foot"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
  </joint>
  <link name="rear_left_foot">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.0000000000000003e-07" ixy="0" ixz="0" iyy="4.0000000000000003e-07" iyz="0" izz="4.0000000000000003e-07"/>
    </inertial>
    <visual>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>
  <joint name="rear_right_haa" type="revolute">
    <parent link="trunk"/>
    <child link="rear_right_hip"/>
    <origin rpy="0 0 0" xyz="-0.21 -0.07 0.0"/>
    <axis xyz="1 0 0"/>
    <limit effort="4.0" lower="-0.7853981633974483" upper="0.5235987755982988" velocity="8.0"/>
  </joint>
  <link name="rear_right_hip">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.02 0"/>
      <mass value="0.10"/>
      <inertia ixx="2.3333333333333336e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2.3333333333333336e-05"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0" xyz="0 -0.02 0"/>
      <geometry>
        <cylinder length="0.04" radius="0.02"/>
      </geometry>
      <material name="hip_blue"/>
    </visual>
  </link>
  <joint name="rear_right_hfe" type="revolute">
    <parent link="rear_right_hip"/>
    <child link="rear_right_thigh"/>
    <origin rpy="0 0 0" xyz="0 -0.04 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-1.2217304763960306" upper="2.6179938779914944" velocity="8.0"/>
  </joint>
  <link name="rear_right_thigh">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.12"/>
      <inertia ixx="0.00017332" ixy="0" ixz="0" iyy="0.00017332" iyz="0" izz="8.64e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.012"/>
      </geometry>
      <material name="thigh_grey"/>
    </visual>
  </link>
  <joint name="rear_right_kfe" type="revolute">
    <parent link="rear_right_thigh"/>
    <child link="rear_right_shank"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
    <axis xyz="0 1 0"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.08726646259971647" velocity="8.0"/>
  </joint>
  <link name="rear_right_shank">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <mass value="0.06"/>
      <inertia ixx="8.546000000000003e-05" ixy="0" ixz="0" iyy="8.546000000000003e-05" iyz="0" izz="1.92e-06"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.065"/>
      <geometry>
        <cylinder length="0.13" radius="0.008"/>
      </geometry>
      <material name="shank_teal"/>
    </visual>
  </link>
  <joint name="rear_right_foot_joint" type="fixed">
    <parent link="rear_right_shank"/>
    <child link="rear_right_foot"/>
    <origin rpy="0 0 0" xyz="0 0 -0.13"/>
  </joint>
  <link name="rear_right_foot">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.0000000000000003e-07" ixy="0" ixz="0" iyy="4.0000000000000003e-07" iyz="0" izz="4.0000000000000003e-07"/>
    </inertial>
    <visual>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>
</robot>
