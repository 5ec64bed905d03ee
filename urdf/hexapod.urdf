<?xml version="1.0" ?>
<!--
  Parametric 3R-leg hexapod (the default robot of hexdyn).

  Every quantity is an xacro argument with the paper's default (see docs/conventions.md and
  docs/paper-reproduction.md). SI units, radians. Render with "hexdyn urdf" with its set option,
  which validates the parameters first, or with plain `xacro hexapod.urdf.xacro name:=value`.

  Kinematics follow the Denavit-Hartenberg tables of the paper (Tables 1 and 2):
    leg frame {0}: at the hip, axes parallel to the body frame;
    joint 1 (coxa):  rotation about z0;           link 1 frame = Rz(theta1)
    joint 2 (femur): at Tx(L1) Rx(alpha1) of link 1, rotation about its z
    joint 3 (tibia): at Tx(L2) of link 2, rotation about its z
    foot frame {3}:  at Tx(L3) of link 3 (the DH frame {3}).
  alpha1 = +90 deg for left legs, -90 deg for right legs. A left leg at theta1 = 90 deg points its
  coxa along +y. Right-leg joint limits mirror the left ones (lower_right = -upper_left).
  Link inertias are about each link's centre of mass, with axes along the DH link frame.
-->
<!-- Rendered by hexdyn from xacro/hexapod.urdf.xacro. Do not edit: change the xacro or use 'hexdyn urdf' with its set option. Parameters differing from the defaults: none -->
<robot name="hexapod">
  <material name="trunk_orange">
    <color rgba="0.95 0.45 0.10 1.0"/>
  </material>
  <material name="coxa_blue">
    <color rgba="0.15 0.35 0.85 1.0"/>
  </material>
  <material name="femur_grey">
    <color rgba="0.30 0.30 0.35 1.0"/>
  </material>
  <material name="tibia_teal">
    <color rgba="0.10 0.65 0.60 1.0"/>
  </material>
  <material name="foot_black">
    <color rgba="0.05 0.05 0.05 1.0"/>
  </material>
  <link name="trunk">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="2.228"/>
      <inertia ixx="0.0031377666666666665" ixy="0" ixz="0" iyy="0.04688083333333334" iyz="0" izz="0.04909026666666668"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <box size="0.50 0.12 0.05"/>
      </geometry>
      <material name="trunk_orange"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <box size="0.50 0.12 0.05"/>
      </geometry>
    </collision>
  </link>
  <joint name="front_left_coxa_joint" type="revolute">
    <parent link="trunk"/>
    <child link="front_left_coxa"/>
    <origin rpy="0 0 0" xyz="0.2328 0.06 0.01"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="0.5235987755982988" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="front_left_coxa">
    <inertial>
      <origin rpy="1.5707963267948966 0 0" xyz="0.0425 0 0"/>
      <mass value="0.152"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.000828" iyz="0" izz="0.000909"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0425 0 0"/>
      <geometry>
        <cylinder length="0.085" radius="0.008"/>
      </geometry>
      <material name="coxa_blue"/>
    </visual>
  </link>
  <joint name="front_left_femur_joint" type="revolute">
    <parent link="front_left_coxa"/>
    <child link="front_left_femur"/>
    <origin rpy="1.5707963267948966 0 0" xyz="0.085 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-1.5707963267948966" upper="1.5707963267948966" velocity="6.0"/>
  </joint>
  <link name="front_left_femur">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0575 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="2.3e-05" ixy="0" ixz="0" iyy="0.000307" iyz="0" izz="0.000291"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0575 0 0"/>
      <geometry>
        <cylinder length="0.115" radius="0.008"/>
      </geometry>
      <material name="femur_grey"/>
    </visual>
  </link>
  <joint name="front_left_tibia_joint" type="revolute">
    <parent link="front_left_femur"/>
    <child link="front_left_tibia"/>
    <origin rpy="0 0 0" xyz="0.115 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="front_left_tibia">
    <inertial>
      <origin rpy="0 0 0" xyz="0.05 0 0"/>
      <mass value="0.106"/>
      <inertia ixx="2.2e-05" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001001"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.05 0 0"/>
      <geometry>
        <cylinder length="0.1" radius="0.008"/>
      </geometry>
      <material name="tibia_teal"/>
    </visual>
  </link>
  <joint name="front_left_foot_joint" type="fixed">
    <parent link="front_left_tibia"/>
    <child link="front_left_foot"/>
    <origin rpy="0 0 0" xyz="0.1 0 0"/>
  </joint>
  <link name="front_left_foot">
    <visual>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
    </collision>
  </link>
  <joint name="front_right_coxa_joint" type="revolute">
    <parent link="trunk"/>
    <child link="front_right_coxa"/>
    <origin rpy="0 0 0" xyz="0.2328 -0.06 0.01"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.5235987755982988" velocity="6.0"/>
  </joint>
  <link name="front_right_coxa">
    <inertial>
      <origin rpy="-1.5707963267948966 0 0" xyz="0.0425 0 0"/>
      <mass value="0.152"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.000828" iyz="0" izz="0.000909"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0425 0 0"/>
      <geometry>
        <cylinder length="0.085" radius="0.008"/>
      </geometry>
      <material name="coxa_blue"/>
    </visual>
  </link>
  <joint name="front_right_femur_joint" type="revolute">
    <parent link="front_right_coxa"/>
    <child link="front_right_femur"/>
    <origin rpy="-1.5707963267948966 0 0" xyz="0.085 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-1.5707963267948966" upper="1.5707963267948966" velocity="6.0"/>
  </joint>
  <link name="front_right_femur">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0575 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="2.3e-05" ixy="0" ixz="0" iyy="0.000307" iyz="0" izz="0.000291"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0575 0 0"/>
      <geometry>
        <cylinder length="0.115" radius="0.008"/>
      </geometry>
      <material name="femur_grey"/>
    </visual>
  </link>
  <joint name="front_right_tibia_joint" type="revolute">
    <parent link="front_right_femur"/>
    <child link="front_right_tibia"/>
    <origin rpy="0 0 0" xyz="0.115 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="front_right_tibia">
    <inertial>
      <origin rpy="0 0 0" xyz="0.05 0 0"/>
      <mass value="0.106"/>
      <inertia ixx="2.2e-05" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001001"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.05 0 0"/>
      <geometry>
        <cylinder length="0.1" radius="0.008"/>
      </geometry>
      <material name="tibia_teal"/>
    </visual>
  </link>
  <joint name="front_right_foot_joint" type="fixed">
    <parent link="front_right_tibia"/>
    <child link="front_right_foot"/>
    <origin rpy="0 0 0" xyz="0.1 0 0"/>
  </joint>
  <link name="front_right_foot">
    <visual>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
    </collision>
  </link>
  <joint name="middle_left_coxa_joint" type="revolute">
    <parent link="trunk"/>
    <child link="middle_left_coxa"/>
    <origin rpy="0 0 0" xyz="0.0 0.06 0.01"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="0.5235987755982988" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="middle_left_coxa">
    <inertial>
      <origin rpy="1.5707963267948966 0 0" xyz="0.0425 0 0"/>
      <mass value="0.152"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.000828" iyz="0" izz="0.000909"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0425 0 0"/>
      <geometry>
        <cylinder length="0.085" radius="0.008"/>
      </geometry>
      <material name="coxa_blue"/>
    </visual>
  </link>
  <joint name="middle_left_femur_joint" type="revolute">
    <parent link="middle_left_coxa"/>
    <child link="middle_left_femur"/>
    <origin rpy="1.5707963267948966 0 0" xyz="0.085 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-1.5707963267948966" upper="1.5707963267948966" velocity="6.0"/>
  </joint>
  <link name="middle_left_femur">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0575 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="2.3e-05" ixy="0" ixz="0" iyy="0.000307" iyz="0" izz="0.000291"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0575 0 0"/>
      <geometry>
        <cylinder length="0.115" radius="0.008"/>
      </geometry>
      <material name="femur_grey"/>
    </visual>
  </link>
  <joint name="middle_left_tibia_joint" type="revolute">
    <parent link="middle_left_femur"/>
    <child link="middle_left_tibia"/>
    <origin rpy="0 0 0" xyz="0.115 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="middle_left_tibia">
    <inertial>
      <origin rpy="0 0 0" xyz="0.05 0 0"/>
      <mass value="0.106"/>
      <inertia ixx="2.2e-05" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001001"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.05 0 0"/>
      <geometry>
        <cylinder length="0.1" radius="0.008"/>
      </geometry>
      <material name="tibia_teal"/>
    </visual>
  </link>
  <joint name="middle_left_foot_joint" type="fixed">
    <parent link="middle_left_tibia"/>
    <child link="middle_left_foot"/>
    <origin rpy="0 0 0" xyz="0.1 0 0"/>
  </joint>
  <link name="middle_left_foot">
    <visual>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
    </collision>
  </link>
  <joint name="middle_right_coxa_joint" type="revolute">
    <parent link="trunk"/>
    <child link="middle_right_coxa"/>
    <origin rpy="0 0 0" xyz="0.0 -0.06 0.01"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.5235987755982988" velocity="6.0"/>
  </joint>
  <link name="middle_right_coxa">
    <inertial>
      <origin rpy="-1.5707963267948966 0 0" xyz="0.0425 0 0"/>
      <mass value="0.152"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.000828" iyz="0" izz="0.000909"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0425 0 0"/>
      <geometry>
        <cylinder length="0.085" radius="0.008"/>
      </geometry>
      <material name="coxa_blue"/>
    </visual>
  </link>
  <joint name="middle_right_femur_joint" type="revolute">
    <parent link="middle_right_coxa"/>
    <child link="middle_right_femur"/>
    <origin rpy="-1.5707963267948966 0 0" xyz="0.085 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-1.5707963267948966" upper="1.5707963267948966" velocity="6.0"/>
  </joint>
  <link name="middle_right_femur">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0575 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="2.3e-05" ixy="0" ixz="0" iyy="0.000307" iyz="0" izz="0.000291"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0575 0 0"/>
      <geometry>
        <cylinder length="0.115" radius="0.008"/>
      </geometry>
      <material name="femur_grey"/>
    </visual>
  </link>
  <joint name="middle_right_tibia_joint" type="revolute">
    <parent link="middle_right_femur"/>
    <child link="middle_right_tibia"/>
    <origin rpy="0 0 0" xyz="0.115 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="middle_right_tibia">
    <inertial>
      <origin rpy="0 0 0" xyz="0.05 0 0"/>
      <mass value="0.106"/>
      <inertia ixx="2.2e-05" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001001"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.05 0 0"/>
      <geometry>
        <cylinder length="0.1" radius="0.008"/>
      </geometry>
      <material name="tibia_teal"/>
    </visual>
  </link>
  <joint name="middle_right_foot_joint" type="fixed">
    <parent link="middle_right_tibia"/>
    <child link="middle_right_foot"/>
    <origin rpy="0 0 0" xyz="0.1 0 0"/>
  </joint>
  <link name="middle_right_foot">
    <visual>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
    </collision>
  </link>
  <joint name="rear_left_coxa_joint" type="revolute">
    <parent link="trunk"/>
    <child link="rear_left_coxa"/>
    <origin rpy="0 0 0" xyz="-0.2328 0.06 0.01"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="0.5235987755982988" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="rear_left_coxa">
    <inertial>
      <origin rpy="1.5707963267948966 0 0" xyz="0.0425 0 0"/>
      <mass value="0.152"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.000828" iyz="0" izz="0.000909"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0425 0 0"/>
      <geometry>
        <cylinder length="0.085" radius="0.008"/>
      </geometry>
      <material name="coxa_blue"/>
    </visual>
  </link>
  <joint name="rear_left_femur_joint" type="revolute">
    <parent link="rear_left_coxa"/>
    <child link="rear_left_femur"/>
    <origin rpy="1.5707963267948966 0 0" xyz="0.085 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-1.5707963267948966" upper="1.5707963267948966" velocity="6.0"/>
  </joint>
  <link name="rear_left_femur">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0575 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="2.3e-05" ixy="0" ixz="0" iyy="0.000307" iyz="0" izz="0.000291"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0575 0 0"/>
      <geometry>
        <cylinder length="0.115" radius="0.008"/>
      </geometry>
      <material name="femur_grey"/>
    </visual>
  </link>
  <joint name="rear_left_tibia_joint" type="revolute">
    <parent link="rear_left_femur"/>
    <child link="rear_left_tibia"/>
    <origin rpy="0 0 0" xyz="0.115 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="rear_left_tibia">
    <inertial>
      <origin rpy="0 0 0" xyz="0.05 0 0"/>
      <mass value="0.106"/>
      <inertia ixx="2.2e-05" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001001"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.05 0 0"/>
      <geometry>
        <cylinder length="0.1" radius="0.008"/>
      </geometry>
      <material name="tibia_teal"/>
    </visual>
  </link>
  <joint name="rear_left_foot_joint" type="fixed">
    <parent link="rear_left_tibia"/>
    <child link="rear_left_foot"/>
    <origin rpy="0 0 0" xyz="0.1 0 0"/>
  </joint>
  <link name="rear_left_foot">
    <visual>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
    </collision>
  </link>
  <joint name="rear_right_coxa_joint" type="revolute">
    <parent link="trunk"/>
    <child link="rear_right_coxa"/>
    <origin rpy="0 0 0" xyz="-0.2328 -0.06 0.01"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="-0.5235987755982988" velocity="6.0"/>
  </joint>
  <link name="rear_right_coxa">
    <inertial>
      <origin rpy="-1.5707963267948966 0 0" xyz="0.0425 0 0"/>
      <mass value="0.152"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.000828" iyz="0" izz="0.000909"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0425 0 0"/>
      <geometry>
        <cylinder length="0.085" radius="0.008"/>
      </geometry>
      <material name="coxa_blue"/>
    </visual>
  </link>
  <joint name="rear_right_femur_joint" type="revolute">
    <parent link="rear_right_coxa"/>
    <child link="rear_right_femur"/>
    <origin rpy="-1.5707963267948966 0 0" xyz="0.085 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-1.5707963267948966" upper="1.5707963267948966" velocity="6.0"/>
  </joint>
  <link name="rear_right_femur">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0575 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="2.3e-05" ixy="0" ixz="0" iyy="0.000307" iyz="0" izz="0.000291"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.0575 0 0"/>
      <geometry>
        <cylinder length="0.115" radius="0.008"/>
      </geometry>
      <material name="femur_grey"/>
    </visual>
  </link>
  <joint name="rear_right_tibia_joint" type="revolute">
    <parent link="rear_right_femur"/>
    <child link="rear_right_tibia"/>
    <origin rpy="0 0 0" xyz="0.115 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="4.0" lower="-2.6179938779914944" upper="2.6179938779914944" velocity="6.0"/>
  </joint>
  <link name="rear_right_tibia">
    <inertial>
      <origin rpy="0 0 0" xyz="0.05 0 0"/>
      <mass value="0.106"/>
      <inertia ixx="2.2e-05" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001001"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963267948966 0" xyz="0.05 0 0"/>
      <geometry>
        <cylinder length="0.1" radius="0.008"/>
      </geometry>
      <material name="tibia_teal"/>
    </visual>
  </link>
  <joint name="rear_right_foot_joint" type="fixed">
    <parent link="rear_right_tibia"/>
    <child link="rear_right_foot"/>
    <origin rpy="0 0 0" xyz="0.1 0 0"/>
  </joint>
  <link name="rear_right_foot">
    <visual>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
    </collision>
  </link>
</robot>
